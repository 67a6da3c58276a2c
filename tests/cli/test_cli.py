#!/usr/bin/env python3
"""Tests of the isocast program (src/cli) run as a user runs it.

    test_cli.py ISOCAST TEST [--volume PATH --dims X Y Z --type T
                              --spacing SX SY SZ --iso-list LIST --iso V]

TEST is one of the names in TESTS below (ctest runs each as cli.<name>).
The volume options default to the shipped sample tests/data/vhf_head_ct_half;
point them at any volume (and its isovalues) to run the same checks there,
e.g. the bench --table1 check on ../shared/data/vhm_hip_ct8.raw.gz:

    test_cli.py build/bin/isocast bench_table1 \\
        --volume ../shared/data/vhm_hip_ct8.raw.gz --dims 512 512 400 \\
        --type uint8 --spacing 1 1 1 --iso-list bone=83,skin=40 --iso 83

Nothing here asserts that a method is unsupported: parc, isbs and isbs-full
may be refused now and measured later, and both must pass.

The v0.3 checks (render_multi_iso, render_clip, render_host_depth,
render_pick) use the first two single values of --iso-list as an outer and
an inner surface (skin and bone by default) and check what the images,
depths and picks must show by the header's contract, so they fail against
a library that ignores a flag.
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(os.path.dirname(HERE), "data")

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class Failure(Exception):
    pass


def expect(cond, message):
    if not cond:
        raise Failure(message)


class Cli:
    def __init__(self, exe, opts):
        self.exe = exe
        self.opts = opts

    def render_args(self):
        return ["render"] + self.volume_args()

    def volume_args(self):
        o = self.opts
        return [o.volume, "--dims", *o.dims, "--type", o.type, "--spacing", *o.spacing]

    def run(self, args, cwd=None):
        p = subprocess.run([self.exe] + args, capture_output=True, text=True, cwd=cwd,
                           timeout=900)
        return p.returncode, p.stdout, p.stderr

    def ok(self, args, cwd=None):
        rc, out, err = self.run(args, cwd)
        expect(rc == 0, "isocast %s: exit %d, stderr: %s" % (" ".join(args), rc, err))
        return out

    def error(self, args, cwd=None):
        """A usage error: exit status 2 and exactly one line on stderr."""
        rc, out, err = self.run(args, cwd)
        lines = err.splitlines()
        expect(rc == 2, "isocast %s: exit %d, want 2 (stderr: %s)" % (" ".join(args), rc, err))
        expect(len(lines) == 1 and lines[0].startswith("isocast: error: "),
               "isocast %s: want one 'isocast: error:' line, got %r" % (" ".join(args), err))
        return lines[0]


def read_png(path):
    """(width, height, rows of RGBA byte tuples, top-down) of an 8-bit RGBA PNG."""
    with open(path, "rb") as f:
        data = f.read()
    expect(data[:8] == PNG_SIGNATURE, "%s is not a PNG" % path)
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            expect((depth, colour, interlace) == (8, 6, 0),
                   "%s: want 8-bit RGBA, not interlaced" % path)
        elif kind == b"IDAT":
            idat += body
    raw = zlib.decompress(idat)
    stride, rows, prev = width * 4, [], bytearray(width * 4)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 4] if i >= 4 else 0
            b = prev[i]
            c = prev[i - 4] if i >= 4 else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[4 * x:4 * x + 4]) for x in range(width)])
        prev = line
    return width, height, rows


def read_pfm(path):
    """(width, height, rows of floats, top-down) of a grey little-endian PFM."""
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(b"\n", 3)
    expect(parts[0] == b"Pf" and float(parts[2]) < 0, "%s is not a little-endian grey PFM" % path)
    width, height = map(int, parts[1].split())
    values = struct.unpack("<%df" % (width * height), parts[3])
    rows = [list(values[y * width:(y + 1) * width]) for y in range(height)]
    return width, height, rows[::-1]  # PFM rows go bottom-to-top


def write_pfm(path, rows):
    """rows top-down, as read_pfm returns them."""
    height, width = len(rows), len(rows[0])
    with open(path, "wb") as f:
        f.write(b"Pf\n%d %d\n-1.0\n" % (width, height))
        for row in rows[::-1]:
            f.write(struct.pack("<%df" % width, *row))


def pixels(rows):
    return [v for row in rows for v in row]


def close_depth(a, b, rel=1e-3):
    """Equal eye depths: both +inf, or within rel of each other."""
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(1.0, abs(a), abs(b))


def close_rgba(a, b, tol=2):
    return all(abs(x - y) <= tol for x, y in zip(a, b))


def luminance(p):
    return (p[0] + p[1] + p[2]) / 3.0


def no_temporaries(directory):
    for root, _, files in os.walk(directory):
        for f in files:
            expect(".tmp." not in f, "temporary file left behind: %s" % os.path.join(root, f))


# --- render -------------------------------------------------------------------

def test_render_bad_flags(cli):
    base = cli.render_args() + ["--iso", cli.opts.iso, "--size", "32x32"]
    # (extra flags, a word the one-line message must contain)
    bad = [
        (["--bsurf-backend", "vulkan"], "--bsurf-backend"), (["--bsurf-backend"], "--bsurf-backend"),
        (["--bsurf-block", "0"], "--bsurf-block"), (["--bsurf-block", "17"], "--bsurf-block"),
        (["--bsurf-block", "2.5"], "--bsurf-block"), (["--bsurf-block", "x"], "--bsurf-block"),
        (["--bsurf-margin", "-1"], "--bsurf-margin"), (["--bsurf-margin", "nan"], "--bsurf-margin"),
        (["--bsurf-margin", "1e9"], "--bsurf-margin"),
        (["--bsurf-max-angle", "181"], "--bsurf-max-angle"),
        (["--bsurf-max-angle", "-5"], "--bsurf-max-angle"),
        (["--bsurf-max-angle", "inf"], "--bsurf-max-angle"),
        (["--parc-cell", "1"], "--parc-cell"), (["--parc-cell", "17"], "--parc-cell"),
        (["--parc-cell", "4x"], "--parc-cell"),
        (["--brick", "yes"], "--brick"), (["--brick"], "--brick"),
        (["--method", "octree"], "octree"),
        (["--turntable", "0"], "--turntable"), (["--turntable", "-3"], "--turntable"),
        (["--turntable", "two"], "--turntable"),
        (["--turn-step", "5"], "--turntable"),  # without --turntable
        (["--turntable", "2", "--turn-step", "abc"], "--turn-step"),
        (["--turntable", "2", "--turn-step", "400"], "--turn-step"),
        (["--turntable", "2", "--out", "frame.png"], "--out"),      # no conversion
        (["--turntable", "2", "--out", "f%d_%d.png"], "--out"),     # two
        (["--turntable", "2", "--out", "f%s.png"], "--out"),        # not %d-style
        (["--turntable", "2", "--out", "f%%_%d.png"], "--out"),     # another %
        (["--turntable", "2", "--out", "f%d%.png"], "--out"),       # a stray %
        (["--turntable", "2", "--out", "f%123d.png"], "--out"),     # absurd width
        (["--turntable", "2", "--depth-out", "d.pfm"], "--depth-out"),
        (["--turntable", "2", "--stats", "s_%d.json"], "--stats"),  # stats is one file
        (["--turntable", "2", "--out", "a%d.png", "--depth-out", "a%d.png"], "same file"),
    ]
    for extra, word in bad:
        line = cli.error(base + extra)
        expect(word in line, "isocast render ... %s: the message should name %r: %s" %
               (" ".join(extra), word, line))


def test_render_bad_scene_flags(cli):
    """The v0.3 flags: each bad value is one line naming the flag, exit 2."""
    base = cli.render_args() + ["--iso", cli.opts.iso, "--size", "32x32"]
    with tempfile.TemporaryDirectory() as d:
        def pfm(name, rows):
            path = os.path.join(d, name)
            write_pfm(path, rows)
            return path
        good = pfm("good.pfm", [[100.0] * 32] * 32)
        small = pfm("small.pfm", [[100.0] * 31] * 32)
        negative = pfm("negative.pfm", [[100.0] * 32] * 31 + [[100.0] * 31 + [-1.0]])
        minus_inf = pfm("minus_inf.pfm", [[-math.inf] * 32] * 32)
        not_pfm = os.path.join(d, "not.pfm")
        with open(not_pfm, "wb") as f:
            f.write(b"P6\n32 32\n255\n" + b"\0" * 3072)
        short = os.path.join(d, "short.pfm")
        with open(good, "rb") as f:
            data = f.read()
        with open(short, "wb") as f:
            f.write(data[:-4])
        others = ["%d" % (1000 + i) for i in range(16)]  # with the base's, 17 surfaces
        bad = [
            (["--iso", "400:1,1"], "--iso"), (["--iso", "400:1,1,2"], "--iso"),
            (["--iso", "400:"], "--iso"), (["--iso", ":1,1,1"], "--iso"),
            (["--iso", "nan:1,1,1"], "--iso"), (["--iso", "400:1,1,1,1,1"], "--iso"),
            (["--iso", "400:-0.5,1,1"], "--iso"), (["--iso", cli.opts.iso], "--iso"),  # twice
            (sum((["--iso", v] for v in others), []), "--iso"),
            (["--clip-plane", "0,0,0,1"], "--clip-plane"), (["--clip-plane", "1,2,3"], "--clip-plane"),
            (["--clip-plane", "1,2,3,x"], "--clip-plane"), (["--clip-plane", "1,nan,0,0"], "--clip-plane"),
            (["--clip-plane"], "--clip-plane"),
            (sum((["--clip-plane", "1,0,0,%d" % i] for i in range(7)), []), "--clip-plane"),
            (["--clip-box", "1,2,3,4,5"], "--clip-box"), (["--clip-box", "5,0,0,1,1,1"], "--clip-box"),
            (["--clip-box", "0,0,0,1,1,inf"], "--clip-box"), (["--clip-box-outside"], "--clip-box"),
            (["--cap-window", "1"], "--cap-window"), (["--cap-window", "1,-1"], "--cap-window"),
            (["--cap-window", "x,1"], "--cap-window"), (["--cap-window", "1e31,1"], "--cap-window"),
            (["--no-cap", "--cap-window", "0,100"], "--cap-window"),
            (["--opacity-threshold", "-0.1"], "--opacity-threshold"),
            (["--opacity-threshold", "1.5"], "--opacity-threshold"),
            (["--opacity-threshold", "x"], "--opacity-threshold"), (["--opacity-threshold"], "--opacity-threshold"),
            (["--host-depth", os.path.join(d, "missing.pfm")], "--host-depth"),
            (["--host-depth", d], "--host-depth"),  # a directory
            (["--host-depth", not_pfm], "--host-depth"), (["--host-depth", short], "--host-depth"),
            (["--host-depth", small], "--host-depth"),
            (["--host-depth", good, "--size", "32x31"], "--host-depth"),
            (["--host-depth", negative], "--host-depth"), (["--host-depth", minus_inf], "--host-depth"),
            (["--host-depth", good, "--turntable", "2"], "--host-depth"),
            (["--pick", "32,0"], "--pick"), (["--pick", "0,32"], "--pick"), (["--pick", "-1,0"], "--pick"),
            (["--pick", "1"], "--pick"), (["--pick", "1,2,3"], "--pick"), (["--pick", "a,b"], "--pick"),
            (["--pick", "1.5,2"], "--pick"), (["--pick", "1,1", "--pick", "2,2"], "--pick"),
            (["--pick", "1,1", "--turntable", "2"], "--pick"),
        ]
        for extra, word in bad:
            line = cli.error(base + extra)
            expect(word in line, "isocast render ... %s: the message should name %r: %s" %
                   (" ".join(extra), word, line))
        size = cli.error(base + ["--host-depth", small])
        expect("31x32" in size and "32x32" in size, "the size error should give both sizes: %s" % size)
        # --color and a colour in the first --iso colour the same surface.
        line = cli.error(cli.render_args() + ["--iso", "400:1,0,0,1", "--color", "0,1,0"])
        expect("--color" in line, "want a message naming --color: %s" % line)
        line = cli.error(cli.render_args() + ["--size", "8x8"])
        expect("--iso" in line, "want a message naming --iso: %s" % line)


def test_render_accel_flags(cli):
    # Every knob accepted with brute and minmax (they ignore them); the
    # values are inside the documented bounds.
    with tempfile.TemporaryDirectory() as d:
        for method in ("brute", "minmax"):
            out = os.path.join(d, method + ".png")
            cli.ok(cli.render_args() + ["--iso", cli.opts.iso, "--size", "48x40", "-q",
                                        "--method", method, "--bsurf-backend", "cpu",
                                        "--bsurf-block", "4", "--bsurf-margin", "1.5",
                                        "--bsurf-max-angle", "20", "--parc-cell", "8",
                                        "--brick", "off", "--out", out])
            with open(out, "rb") as f:
                expect(f.read(8) == PNG_SIGNATURE, "%s is not a PNG" % out)


def check_png(path, width, height):
    with open(path, "rb") as f:
        head = f.read(24)
    expect(head[:8] == PNG_SIGNATURE, "%s is not a PNG" % path)
    w = int.from_bytes(head[16:20], "big")
    h = int.from_bytes(head[20:24], "big")
    expect((w, h) == (width, height), "%s is %dx%d, want %dx%d" % (path, w, h, width, height))


def test_render_turntable(cli):
    for method in ("brute", "minmax"):
        with tempfile.TemporaryDirectory() as d:
            stats = os.path.join(d, "stats.jsonl")
            out = cli.ok(cli.render_args() + [
                "--iso", cli.opts.iso, "--size", "40x32", "--method", method,
                "--turntable", "3", "--turn-step", "15",
                "--out", os.path.join(d, "frame_%03d.png"),
                "--depth-out", os.path.join(d, "depth_%d.pfm"), "--stats", stats])
            names = sorted(os.listdir(d))
            want = sorted(["frame_000.png", "frame_001.png", "frame_002.png",
                           "depth_0.pfm", "depth_1.pfm", "depth_2.pfm", "stats.jsonl"])
            expect(names == want, "%s turntable wrote %s, want %s" % (method, names, want))
            for i in range(3):
                check_png(os.path.join(d, "frame_%03d.png" % i), 40, 32)
                with open(os.path.join(d, "depth_%d.pfm" % i), "rb") as f:
                    expect(f.read(3) == b"Pf\n", "depth_%d.pfm is not a grey PFM" % i)
            with open(stats) as f:
                lines = f.read().splitlines()
            expect(len(lines) == 3, "%s: %d JSON lines, want 3" % (method, len(lines)))
            for i, line in enumerate(lines):
                o = json.loads(line)
                expect(o["frame"] == i, "line %d has frame %r" % (i, o["frame"]))
                expect(math.isclose(o["turn_deg"], 15 * i), "line %d turn %r" % (i, o["turn_deg"]))
                expect(o["method"] == method and o["width"] == 40 and o["height"] == 32,
                       "line %d: %r" % (i, o))
                for k in ("ms_total", "ms_raycast", "ms_surface", "ms_polygon", "rays_cast",
                          "rays_ruled_out", "polygons", "full_frame"):
                    expect(isinstance(o[k], (int, float)), "line %d: %s is %r" % (i, k, o.get(k)))
            expect(len([l for l in out.splitlines() if l.startswith("isocast: frame ")]) == 3,
                   "want one summary line per frame, got %r" % out)
            # The frames turn: the first and the last image differ.
            with open(os.path.join(d, "frame_000.png"), "rb") as a, \
                    open(os.path.join(d, "frame_002.png"), "rb") as b:
                expect(a.read() != b.read(), "turntable frames 0 and 2 are identical")


def test_render_turntable_atomic(cli):
    # Frame 1's file cannot be created (its directory is missing) after frame
    # 0 has rendered: nothing at all may be left, not even frame 0.
    with tempfile.TemporaryDirectory() as d:
        os.mkdir(os.path.join(d, "f0"))
        line = cli.error(cli.render_args() + [
            "--iso", cli.opts.iso, "--size", "24x24", "--method", "brute", "-q",
            "--turntable", "3", "--out", os.path.join(d, "f%d", "img.png"),
            "--stats", os.path.join(d, "stats.jsonl")])
        expect("f1" in line, "the error should name the missing frame file: %s" % line)
        left = sorted(os.listdir(d))
        expect(left == ["f0"], "left behind: %s" % left)
        expect(os.listdir(os.path.join(d, "f0")) == [], "left in f0: %s" %
               os.listdir(os.path.join(d, "f0")))
    # An unwritable first output fails before any work.
    with tempfile.TemporaryDirectory() as d:
        cli.error(cli.render_args() + [
            "--iso", cli.opts.iso, "--size", "24x24", "--turntable", "2",
            "--out", os.path.join(d, "x%d.png"), "--depth-out", os.path.join(d, "no", "d%d.pfm")])
        expect(os.listdir(d) == [], "left behind: %s" % os.listdir(d))


def test_render_unsupported_method(cli):
    # Each method either renders or is refused with one line and exit 2.
    for method in ("brute", "minmax", "parc", "isbs", "isbs-full"):
        rc, out, err = cli.run(cli.render_args() + ["--iso", cli.opts.iso, "--size", "24x24",
                                                    "--method", method, "-q"])
        if rc == 0:
            expect(err == "", "%s: stderr %r" % (method, err))
        else:
            expect(rc == 2 and len(err.splitlines()) == 1 and
                   err.startswith("isocast: error: cannot use --method " + method),
                   "%s: exit %d, stderr %r" % (method, rc, err))


# --- v0.3: several surfaces, clipping, host depth, pick ---------------------------

def two_surfaces(cli):
    """An outer and an inner isovalue: the first two single values of --iso-list."""
    singles = [item.split("=")[-1] for item in cli.opts.iso_list.split(",")]
    singles = [v for v in singles if "+" not in v]
    expect(len(singles) >= 2, "--iso-list needs two single values (outer, inner): %r" %
           cli.opts.iso_list)
    return singles[0], singles[1]


def volume_frame(cli):
    """The world box's centre and radius, and an eye on its -y side looking
    along +y, so a point's eye depth is its y minus the eye's."""
    o = cli.opts
    hi = [(int(n) - 1) * float(sp) for n, sp in zip(o.dims, o.spacing)]
    centre = [h / 2 for h in hi]
    radius = math.sqrt(sum(h * h for h in hi)) / 2
    eye = [centre[0], centre[1] - 4 * radius, centre[2]]
    args = ["--eye", "%r,%r,%r" % tuple(eye), "--center", "%r,%r,%r" % tuple(centre),
            "--up", "0,0,1"]
    return hi, centre, eye, args


class Frame:
    """One render's image and eye depth, flattened top-down."""

    def __init__(self, cli, directory, name, extra, size=(64, 64)):
        png = os.path.join(directory, name + ".png")
        pfm = os.path.join(directory, name + ".pfm")
        self.args = extra
        self.stdout = cli.ok(cli.render_args() + ["--size", "%dx%d" % size, "--out", png,
                                                  "--depth-out", pfm] + extra)
        self.width, self.height, rgba = read_png(png)
        _, _, depth = read_pfm(pfm)
        self.rgba, self.depth = pixels(rgba), pixels(depth)
        self.pfm = pfm

    def hits(self):
        return [i for i, z in enumerate(self.depth) if not math.isinf(z)]


def expect_same(a, b, what):
    """Same depths everywhere (within 1e-3), same colours (within 2/255) on all
    but 0.5% of the pixels."""
    depth_off = [i for i in range(len(a.depth)) if not close_depth(a.depth[i], b.depth[i])]
    rgba_off = [i for i in range(len(a.rgba)) if not close_rgba(a.rgba[i], b.rgba[i])]
    expect(len(depth_off) <= len(a.depth) // 200 and len(rgba_off) <= len(a.rgba) // 200,
           "%s: %d pixels of other depth (first %s: %s vs %s), %d of other colour "
           "(render %s against %s)" %
           (what, len(depth_off), depth_off[:1], [a.depth[i] for i in depth_off[:1]],
            [b.depth[i] for i in depth_off[:1]], len(rgba_off), a.args, b.args))


def test_render_multi_iso(cli):
    outer, inner = two_surfaces(cli)
    glass = outer + ":1,0.8,0.7,0.3"
    with tempfile.TemporaryDirectory() as d:
        # The CLI's side: given colours, the default palette, stats, summary.
        stats = os.path.join(d, "s.json")
        out = cli.ok(cli.render_args() + ["--size", "24x24", "--iso", glass, "--iso", inner,
                                          "--iso", "12345", "--stats", stats])
        with open(stats) as f:
            doc = json.load(f)
        surfs = doc["isosurfaces"]
        expect([x["value"] for x in surfs] == [float(outer), float(inner), 12345.0] and
               doc["iso"] == float(outer), "stats isosurfaces %r, iso %r" % (surfs, doc["iso"]))
        expect(surfs[0]["rgba"] == [1, 0.8, 0.7, 0.3], "given colour %r" % surfs[0]["rgba"])
        palette = [tuple(x["rgba"]) for x in surfs[1:]]
        expect(len(set(palette + [(1, 0.94, 0.86, 1)])) == 3 and
               all(c[3] == 1 and all(0 <= v <= 1 for v in c) for c in palette),
               "default colours should be distinct from each other and the single default, "
               "opaque: %r" % palette)
        expect(("iso %g+%g+12345" % (float(outer), float(inner))) in out, "summary: %r" % out)
        cli.ok(cli.render_args() + ["--size", "8x8", "--iso", inner, "--stats", stats, "-q"])
        with open(stats) as f:
            one = json.load(f)["isosurfaces"]
        expect(one == [{"value": float(inner), "rgba": [1, 0.94, 0.86, 1]}],
               "a lone --iso keeps the single-surface default colour: %r" % one)
        cli.ok(cli.render_args() + ["--size", "8x8", "--iso", inner, "--iso", outer,
                                    "--color", "0,1,0,0.5", "--stats", stats, "-q"])
        with open(stats) as f:
            two = json.load(f)["isosurfaces"]
        expect(two[0]["rgba"] == [0, 1, 0, 0.5], "--color colours the first --iso: %r" % two)
        # "iso" is the float's shortest decimal, as "value" is (not 100.09999847).
        cli.ok(cli.render_args() + ["--size", "8x8", "--iso", "100.1", "--stats", stats, "-q"])
        with open(stats) as f:
            text = f.read()
        expect('"iso": 100.1,' in text and '"value": 100.1,' in text,
               "the isovalue 100.1 in the stats: %r" % text[:400])

        # The library's side, by the header's contract. The inner surface has
        # one colour throughout (given second, it would get the palette's).
        solid = inner + ":1,0.94,0.86,1"
        bone = Frame(cli, d, "bone", ["--iso", solid])
        expect(len(bone.hits()) > 100, "the inner surface should cover some pixels")
        # A surface of opacity 0 is crossed but neither shaded nor in depth.
        expect_same(Frame(cli, d, "hidden", ["--iso", outer + ":1,0,0,0", "--iso", solid]), bone,
                    "an outer surface of opacity 0 should leave the inner one as it is alone")
        # An opaque outer surface hides the inner one.
        skin = Frame(cli, d, "skin", ["--iso", outer])
        expect_same(Frame(cli, d, "skin_first", ["--iso", outer, "--iso", inner]), skin,
                    "an opaque outer surface should look as it does alone")
        # Translucent: depth is the first visible crossing's; the inner
        # surface shows through where it lies behind.
        alone = Frame(cli, d, "glass", ["--iso", glass])
        both = Frame(cli, d, "glass_bone", ["--iso", glass, "--iso", inner])
        off = [i for i in range(len(both.depth)) if not close_depth(both.depth[i], alone.depth[i])]
        expect(len(off) <= len(both.depth) // 200,
               "translucent outer surface: the depth should be its own, %d pixels differ" % len(off))
        brighter = [i for i in bone.hits() if luminance(both.rgba[i]) > luminance(alone.rgba[i]) + 10]
        expect(len(brighter) >= len(bone.hits()) // 5,
               "the inner surface should show through the translucent outer one: %d of %d "
               "inner-surface pixels are brighter" % (len(brighter), len(bone.hits())))
        # --opacity-threshold 0: the first visible surface only.
        first = Frame(cli, d, "first", ["--iso", glass, "--iso", inner, "--opacity-threshold", "0"])
        expect_same(first, Frame(cli, d, "glass_first", ["--iso", glass, "--opacity-threshold", "0"]),
                    "--opacity-threshold 0 should stop at the first visible surface")
        dimmer = [i for i in bone.hits() if luminance(first.rgba[i]) + 10 < luminance(both.rgba[i])]
        expect(len(dimmer) >= len(bone.hits()) // 5,
               "--opacity-threshold 0 should hide the inner surface: %d of %d pixels" %
               (len(dimmer), len(bone.hits())))


def test_render_clip(cli):
    outer, _ = two_surfaces(cli)
    hi, centre, eye, camera = volume_frame(cli)
    plane_depth = centre[1] - eye[1]  # the plane y = centre's, facing the eye
    near = lambda z: abs(z - plane_depth) <= 1e-3 * plane_depth
    with tempfile.TemporaryDirectory() as d:
        base = ["--iso", outer] + camera
        whole = Frame(cli, d, "whole", base)
        expect(any(whole.depth[i] < plane_depth for i in whole.hits()),
               "the surface should reach in front of the plane through the centre")
        # Keep y >= the centre's: no hit nearer than the plane; where the
        # ray enters the solid at the plane, a cap at the plane's depth.
        cut = ["--clip-plane", "0,1,0,%r" % -centre[1]]
        capped = Frame(cli, d, "capped", base + cut)
        hits = capped.hits()
        expect(len(hits) > 100, "the clipped surface should still cover some pixels")
        expect(all(capped.depth[i] >= plane_depth * (1 - 1e-4) for i in hits),
               "a hit in front of the clip plane (depth %r < %r)" %
               (min(capped.depth[i] for i in hits), plane_depth))
        caps = [i for i in hits if near(capped.depth[i])]
        expect(len(caps) >= len(hits) // 4, "only %d of %d pixels show a cap at the plane" %
               (len(caps), len(hits)))
        open_cut = Frame(cli, d, "open", base + cut + ["--no-cap"])
        opened = [i for i in open_cut.hits() if near(open_cut.depth[i])]
        expect(len(opened) <= max(2, len(caps) // 20),
               "--no-cap: %d pixels still at the plane's depth (%d with caps)" % (len(opened), len(caps)))
        expect(all(open_cut.depth[i] >= plane_depth * (1 - 1e-4) for i in open_cut.hits()),
               "--no-cap: a hit in front of the clip plane")
        # The caps' grey map: a window below every value is white, above black.
        white = Frame(cli, d, "white", base + cut + ["--cap-window", "-1e29,1"])
        black = Frame(cli, d, "black", base + cut + ["--cap-window", "1e29,1"])
        mean = lambda f: sum(luminance(f.rgba[i]) for i in caps) / len(caps)
        expect(mean(white) > mean(black) + 0.3 * 255,
               "--cap-window: caps below the window %.1f, above it %.1f (of 255)" %
               (mean(black), mean(white)))
        # Two planes keep what both keep: x >= the centre's too empties the
        # image's left half (+x is to the right, the plane passes the eye).
        half = Frame(cli, d, "half", base + cut + ["--clip-plane", "1,0,0,%r" % -centre[0]])
        left = [i for i in half.hits() if i % half.width < half.width // 2 - 1]
        expect(half.hits() and not left, "two clip planes: %d hits in the left half" % len(left))

        # A box inside the volume: every hit within its depth range.
        lo = [0.25 * hi[0], 0.3 * hi[1], 0.25 * hi[2]]
        up = [0.75 * hi[0], hi[1], 0.75 * hi[2]]
        box = "%r,%r,%r,%r,%r,%r" % tuple(lo + up)
        inside = Frame(cli, d, "box", base + ["--clip-box", box])
        front, back = lo[1] - eye[1], up[1] - eye[1]
        expect(any(whole.depth[i] < front for i in whole.hits()),
               "the box should cut the surface's front")
        expect(len(inside.hits()) > 50 and
               all(front * (1 - 1e-4) <= inside.depth[i] <= back * (1 + 1e-4) for i in inside.hits()),
               "--clip-box: hits outside the box's depth range [%r, %r]: %r" %
               (front, back, sorted(inside.depth[i] for i in inside.hits())[:3]))
        expect(any(near_z for near_z in (abs(inside.depth[i] - front) <= 1e-3 * front
                                         for i in inside.hits())),
               "--clip-box: no cap on the box's front face")
        # Boxes that keep everything, or nothing.
        everything = "%r,%r,%r,%r,%r,%r" % (-1, -1, -1, hi[0] + 1, hi[1] + 1, hi[2] + 1)
        far_away = "%r,%r,%r,%r,%r,%r" % tuple([10 * max(hi) + 1] * 3 + [10 * max(hi) + 2] * 3)
        expect_same(Frame(cli, d, "all", base + ["--clip-box", everything]), whole,
                    "a clip box around the whole volume should cut nothing")
        expect_same(Frame(cli, d, "out_far", base + ["--clip-box", far_away, "--clip-box-outside"]),
                    whole, "--clip-box-outside of a box away from the volume should cut nothing")
        none = Frame(cli, d, "out_all", base + ["--clip-box", everything, "--clip-box-outside"])
        expect(not none.hits(), "--clip-box-outside of the whole volume: %d hits" % len(none.hits()))


def test_render_host_depth(cli):
    outer, _ = two_surfaces(cli)
    with tempfile.TemporaryDirectory() as d:
        ref = Frame(cli, d, "ref", ["--iso", outer])
        hits = sorted(ref.depth[i] for i in ref.hits())
        expect(len(hits) > 100, "the surface should cover some pixels")
        wall = hits[len(hits) // 2]  # half the surface in front of it, half behind
        w, h = ref.width, ref.height
        # The host's geometry: a wall at depth `wall` on the left half, nothing
        # on the right; NaN (no geometry either) on the first rows.
        host = [[(math.nan if y < 4 else wall) if x < w // 2 else math.inf for x in range(w)]
                for y in range(h)]
        host_pfm = os.path.join(d, "host.pfm")
        write_pfm(host_pfm, host)
        got = Frame(cli, d, "got", ["--iso", outer, "--host-depth", host_pfm])
        flat = pixels(host)
        counts = {"free": 0, "nearer": 0, "behind": 0}
        for i in range(w * h):
            z, r, hz = got.depth[i], ref.depth[i], flat[i]
            if math.isnan(hz) or math.isinf(hz):
                kind, ok = "free", close_depth(z, r) and close_rgba(got.rgba[i], ref.rgba[i])
            elif r < hz:
                kind, ok = "nearer", close_depth(z, r) and close_rgba(got.rgba[i], ref.rgba[i])
            else:
                # The ray ends at the wall: nothing drawn, the wall's depth.
                kind, ok = "behind", close_depth(z, hz) and got.rgba[i] == (0, 0, 0, 255)
            expect(ok, "pixel %d,%d (%s of the host's depth %r): depth %r colour %r, alone %r %r" %
                   (i % w, i // w, kind, hz, z, got.rgba[i], r, ref.rgba[i]))
            counts[kind] += 1
        expect(all(counts.values()), "every kind of pixel should occur: %r" % counts)
        # The pick sees the host's geometry of the render too.
        behind = [i for i in ref.hits() if flat[i] == wall and ref.depth[i] > wall * 1.01]
        expect(behind, "no surface pixel behind the wall")
        i = behind[len(behind) // 2]
        out = cli.ok(cli.render_args() + ["--size", "%dx%d" % (w, h), "--iso", outer,
                                          "--host-depth", host_pfm, "--pick", "%d,%d" % (i % w, i // w)])
        expect(json.loads(out)["hit"] is False, "a pick behind the host's wall: %s" % out)


PICK_KEYS = ["x", "y", "hit", "surface", "cap", "position", "normal", "value", "t", "depth"]


def pick(cli, extra):
    out = cli.ok(cli.render_args() + extra)
    lines = out.splitlines()
    expect(len(lines) == 1, "--pick should print one JSON line and nothing else: %r" % out)
    o = json.loads(lines[0])
    expect(list(o) == PICK_KEYS, "pick keys %r, want %r" % (list(o), PICK_KEYS))
    return o


def test_render_pick(cli):
    outer, inner = two_surfaces(cli)
    hi, centre, eye, camera = volume_frame(cli)
    size = ["--size", "64x64"]
    with tempfile.TemporaryDirectory() as d:
        frame = Frame(cli, d, "ref", ["--iso", outer] + camera)
        px = 32 * 64 + 32
        expect(not math.isinf(frame.depth[px]), "the centre pixel should hit the surface")
        p = pick(cli, size + ["--iso", outer, "--pick", "32,32"] + camera)
        expect(p["x"] == 32 and p["y"] == 32 and p["hit"] is True and p["surface"] == 0 and
               p["cap"] is False, "pick at the centre: %r" % p)
        expect(all(isinstance(p[k], list) and len(p[k]) == 3 for k in ("position", "normal")) and
               all(isinstance(p[k], (int, float)) for k in ("value", "t", "depth")),
               "pick value types: %r" % p)
        pos, normal = p["position"], p["normal"]
        expect(abs(math.sqrt(sum(v * v for v in normal)) - 1) < 1e-6, "normal not unit: %r" % normal)
        expect(sum(n * (e - q) for n, e, q in zip(normal, eye, pos)) > 0,
               "the normal should face the eye: %r" % p)
        expect(close_depth(p["depth"], frame.depth[px]), "pick depth %r, the render's %r" %
               (p["depth"], frame.depth[px]))
        expect(close_depth(p["depth"], pos[1] - eye[1]), "depth %r, position %r" % (p["depth"], pos))
        expect(close_depth(p["t"], math.dist(pos, eye)), "t %r is not the eye distance" % p["t"])
        # The value lies near the isovalue (linear intersection: within a
        # few percent of the surfaces' distance).
        expect(abs(p["value"] - float(outer)) <= 0.1 * abs(float(inner) - float(outer)),
               "value %r at isovalue %s" % (p["value"], outer))
        # Nothing under a corner.
        miss = pick(cli, size + ["--iso", outer, "--pick", "0,0"] + camera)
        expect(miss["hit"] is False and miss["cap"] is False and
               all(miss[k] is None for k in ("surface", "position", "normal", "value", "t", "depth")),
               "a miss: %r" % miss)
        # surface is the index in the order given, whatever the values.
        under = pick(cli, size + ["--iso", inner, "--iso", outer + ":1,0,0,0", "--pick", "32,32"] + camera)
        expect(under["hit"] and under["surface"] == 0 and
               abs(under["value"] - float(inner)) <= 0.1 * abs(float(inner) - float(outer)),
               "under an invisible outer surface, the inner one (index 0): %r" % under)
        over = pick(cli, size + ["--iso", inner, "--iso", outer, "--pick", "32,32"] + camera)
        expect(over["hit"] and over["surface"] == 1 and close_depth(over["depth"], p["depth"]),
               "the opaque outer surface given second (index 1): %r" % over)
        # A cap: where the clip plane cuts the solid, facing the eye.
        cap = pick(cli, size + ["--iso", outer, "--clip-plane", "0,1,0,%r" % -centre[1],
                                "--pick", "32,32"] + camera)
        expect(cap["hit"] and cap["cap"] is True and cap["surface"] == 0 and
               close_depth(cap["depth"], centre[1] - eye[1]) and
               abs(cap["normal"][1] + 1) < 1e-6 and abs(cap["position"][1] - centre[1]) < 1e-3 * hi[1],
               "a cap at the clip plane: %r" % cap)
        # The pick's output files are written as a render's.
        png = os.path.join(d, "with_pick.png")
        pick(cli, size + ["--iso", outer, "--pick", "5,6", "--out", png] + camera)
        check_png(png, 64, 64)


# --- bench ----------------------------------------------------------------------

def test_bench_bad_flags(cli):
    base = ["bench"] + cli.volume_args() + ["--iso-list", cli.opts.iso_list]
    for extra in (["--table1-steps", "5"],              # needs --table1
                  ["--parc-cells", "4"], ["--backends", "cpu"], ["--brick", "on"],
                  ["--table1", "--table1-steps", "0"], ["--table1", "--table1-steps", "5,x"],
                  ["--table1", "--parc-cells", "1"], ["--table1", "--parc-cells", "32"],
                  ["--table1", "--backends", "dx"], ["--table1", "--frames", "0"],
                  ["--table1", "--isect-list", "linear,exact"],
                  ["--table1", "--bsurf-block", "99"], ["--table1", "--methods", "fast"]):
        cli.error(base + extra)
    cli.error(["bench"] + cli.volume_args() + ["--iso-list", "a=1+2"])  # multi needs --table1


def test_bench_legacy(cli):
    # bench without --table1 keeps its rows and JSON keys.
    with tempfile.TemporaryDirectory() as d:
        js = os.path.join(d, "b.json")
        cli.ok(["bench"] + cli.volume_args() + ["--iso", cli.opts.iso, "--frames", "2",
                                                "--size", "48x48", "--json", js])
        with open(js) as f:
            doc = json.load(f)
        expect(sorted(doc) == sorted(["machine", "library_version", "volume", "size", "frames",
                                      "threads", "step", "degrees_per_frame", "camera", "rows"]),
               "legacy bench JSON keys: %s" % sorted(doc))
        expect([r["method"] for r in doc["rows"]] == ["brute", "minmax"], "rows %r" % doc["rows"])


def test_bench_table1(cli):
    with tempfile.TemporaryDirectory() as d:
        js = os.path.join(d, "t1.json")
        out = cli.ok(["bench", "--table1"] + cli.volume_args() +
                     ["--iso-list", cli.opts.iso_list, "--frames", "3", "--size", "64x64",
                      "--json", js])
        no_temporaries(d)
        with open(js) as f:
            doc = json.load(f)
        for k in ("machine", "library_version", "volume", "size", "threads", "isect", "frames",
                  "protocol", "rows", "paper_table1", "features"):
            expect(k in doc, "table1 JSON has no %r" % k)
        expect(doc["mode"] == "table1" and doc["frames"] == 3 and doc["threads"] == 2 and
               doc["isect"] == "linear", "table1 header: %r" % {k: doc[k] for k in
                                                                ("mode", "frames", "threads", "isect")})
        expect(doc["protocol"]["steps_deg"] == [5, 20], "steps %r" % doc["protocol"]["steps_deg"])
        scenes = [s.split("=")[0] for s in cli.opts.iso_list.split(",")]
        rows = doc["rows"]
        backends = ["cpu", "gl"] if doc["features"]["osmesa"] else ["cpu"]
        # Every scene x step has brute and minmax, 4 PARC sizes and one
        # isbs and isbs-full per backend.
        for scene in scenes:
            for step in (5, 20):
                group = [r for r in rows if r["scene"] == scene and r["step_deg"] == step]
                methods = sorted((r["method"], r["backend"] or "", r["parc_cell"] or 0)
                                 for r in group)
                want = sorted([("brute", "", 0), ("minmax", "", 0)] +
                              [("parc", b, c) for b in backends for c in (2, 4, 8, 16)] +
                              [("isbs", b, 0) for b in backends] +
                              [("isbs-full", b, 0) for b in backends])
                expect(methods == want, "%s %d: rows %s, want %s" % (scene, step, methods, want))
        for r in rows:
            expect(r["status"] in ("ok", "unsupported"), "row status %r" % r["status"])
            single = len(r["isovalues"]) == 1
            if r["method"] in ("brute", "minmax") and single:
                expect(r["status"] == "ok", "%s %s refused: %s" % (r["scene"], r["method"],
                                                                  r.get("error")))
            if r["status"] != "ok":
                expect(r["error"], "an unsupported row says why")
                continue
            expect(r["frames"] == 3 and len(r["ms_total_per_frame"]) == 4,
                   "%s: frames %r" % (r["case_name"], r["frames"]))
            expect(r["frame0"]["full_frame"] == 1, "%s: frame 0 is not a full frame" % r["case_name"])
            for k in ("total", "surface", "polygon", "raycast"):
                v = r["median_ms"][k]
                expect(isinstance(v, (int, float)) and v >= 0, "%s median %s = %r" %
                       (r["case_name"], k, v))
            for k in ("polygons", "rays_cast", "rays_ruled_out"):
                expect(isinstance(r["median"][k], (int, float)), "%s: %s" % (r["case_name"], k))
            expect(0 <= r["full_frames"] <= 3, "full_frames %r" % r["full_frames"])
            if r["method"] == "brute":
                expect(math.isclose(r["vs_brute"], 1.0), "brute vs brute %r" % r["vs_brute"])
            elif r["method"] == "minmax":
                expect(r["vs_brute"] > 0, "minmax vs brute %r" % r["vs_brute"])
        # Each several-surface row beside the same image made one surface per
        # pass (the last alone, opaque, with its eye depth; each other alone at
        # its opacity ending at that depth; composited), and beside the plain
        # sum of its surfaces' single-surface rows when the run has them.
        def same_config(a, b):
            return all(a[k] == b[k] for k in ("case", "method", "backend", "parc_cell", "step_deg"))

        def median(v):
            v = sorted(v)
            n = len(v)
            return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])
        comps = doc["pass_comparison"]
        want = opaque = 0
        w, h = doc["size"]
        for r in rows:
            if len(r["isovalues"]) < 2 or r["status"] != "ok":
                continue
            want += 1
            name = "%s %s %g deg" % (r["scene"], r["case_name"], r["step_deg"])
            c = [c for c in comps if c["scene"] == r["scene"] and same_config(c, r)]
            expect(len(c) == 1, "%s: %d comparisons" % (name, len(c)))
            c = c[0]
            expect(c["one_pass_ms"] == r["median_ms"]["total"], "%s: one pass %r" % (name, c))
            two = c["two_pass"]
            isos = r["isovalues"]
            passes = two["passes"]
            expect([p["isovalue"] for p in passes] == [isos[-1]] + isos[:-1] and
                   passes[0]["opacity"] == 1 and passes[0]["writes_eye_depth"] and
                   not passes[0]["host_depth"] and
                   all(p["opacity"] == 0.3 and p["host_depth"] and not p["writes_eye_depth"]
                       for p in passes[1:]),
                   "%s: passes %r" % (name, passes))
            expect(two["includes_composite"] is True and two["composite_ms"] >= 0,
                   "%s: two pass %r" % (name, two))
            for p in passes + [two]:
                expect(len(p["ms_per_frame"]) == 4 and
                       math.isclose(p["ms"], median(p["ms_per_frame"][1:])),
                       "%s: the median of %r" % (name, p))
            for f in range(4):
                renders = sum(p["ms_per_frame"][f] for p in passes)
                expect(two["ms_per_frame"][f] >= renders - 1e-9,
                       "%s frame %d: two pass %r < its renders %r" % (name, f,
                                                                    two["ms_per_frame"][f], renders))
            expect(math.isclose(c["one_pass_over_two_pass"], c["one_pass_ms"] / two["ms"]),
                   "%s: one pass / two pass %r" % (name, c["one_pass_over_two_pass"]))
            im = c["image_check"]
            expect(im["frame"] == 3 and im["pixels"] == w * h and im["tolerance_255"] == 2 and
                   0 <= im["differing_at_opacity_threshold"] <= im["differing"] <= im["pixels"] and
                   im["differing_at_opacity_threshold"] <= im["reached_opacity_threshold_over_opaque"]
                   <= im["reached_opacity_threshold"] <= im["pixels"] and
                   math.isclose(im["differing_fraction"], im["differing"] / im["pixels"]) and
                   0 <= im["max_diff_255"] <= 255, "%s: image check %r" % (name, im))
            # The two pipelines draw the same image but where the one pass
            # stopped at the opacity threshold before the opaque surface.
            expect(im["differing"] - im["differing_at_opacity_threshold"] <= 0.01 * im["pixels"],
                   "%s: the two-pass image differs on %d of %d pixels" % (name, im["differing"],
                                                                          im["pixels"]))
            parts = [[q for q in rows if q["isovalues"] == [v] and q["status"] == "ok" and
                      same_config(q, r)] for v in isos]
            if not all(parts):
                expect(c["opaque_sum"] is None, "%s: opaque sum %r" % (name, c["opaque_sum"]))
                continue
            opaque += 1
            o = c["opaque_sum"]
            total = sum(p[0]["median_ms"]["total"] for p in parts)
            expect([p["ms"] for p in o["parts"]] == [p[0]["median_ms"]["total"] for p in parts] and
                   [p["isovalue"] for p in o["parts"]] == isos and
                   math.isclose(o["ms"], total) and
                   math.isclose(o["one_pass_over_opaque_sum"], r["median_ms"]["total"] / total),
                   "%s: opaque sum %r against rows %r" % (name, o, [p[0] for p in parts]))
        expect(len(comps) == want, "%d comparisons, want %d" % (len(comps), want))
        expect(not want or "Several surfaces in one pass against one pass per surface for the "
               "same image" in out, "the one-pass comparison is not printed")
        expect(not opaque or "Not the same image, kept for reference" in out,
               "the opaque-sum comparison is not printed")
        ratios = doc["paper_table1"]["skin_bone_one_pass_over_sum"]
        expect(math.isclose(ratios["PC"]["brute"], 21.19 / (18.40 + 21.24)) and
               math.isclose(ratios["SGI"]["isbs_full"], 1.60 / (0.74 + 0.58)),
               "the paper's one pass / sum %r" % ratios)
        # The paper's figures, labelled as such.
        paper = doc["paper_table1"]
        expect("1999" in paper["note"] and paper["units"] == "seconds", "paper note %r" % paper)
        bone = [s for s in paper["scenes"] if s["scene"] == "bone"][0]
        expect(bone["PC"]["isbs_full"]["total"] == 0.51 and bone["PC"]["brute_total"] == 21.24,
               "paper bone PC %r" % bone["PC"])
        expect("Table 1 (this machine" in out and "The paper's Table 1" in out,
               "the printed tables are missing")


TESTS = {name[5:]: fn for name, fn in globals().items() if name.startswith("test_")}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("isocast")
    ap.add_argument("test", choices=sorted(TESTS))
    ap.add_argument("--volume", default=os.path.join(DATA, "vhf_head_ct_half.raw.gz"))
    ap.add_argument("--dims", nargs=3, default=["128", "128", "117"])
    ap.add_argument("--type", default="int16")
    ap.add_argument("--spacing", nargs=3, default=["2", "2", "2"])
    ap.add_argument("--iso", default="400")
    ap.add_argument("--iso-list", default="skin=-500,bone=400,skin+bone=-500+400")
    opts = ap.parse_args()
    try:
        TESTS[opts.test](Cli(opts.isocast, opts))
    except Failure as e:
        print("FAIL %s: %s" % (opts.test, e))
        return 1
    print("ok %s" % opts.test)
    return 0


if __name__ == "__main__":
    sys.exit(main())
