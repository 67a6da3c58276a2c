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
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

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
