#!/usr/bin/env python3
"""A/B frame times of two builds of libisocast, frame by frame in turn.

On a shared machine two benchmark runs a minute apart can differ by 20 to
40%, more than most changes are worth. Here build A and build B each run
in their own process (tests/bench/ab_frames.c, compiled against each
build's library) and hand a token back and forth: A renders frame i, then
B renders frame i, then A frame i+1, ... So each pair of frames is
measured seconds apart under the same load, and the median of the
per-frame ratios B/A is what to quote. An A/A run of one build shows the
method's own spread (about 1%).

  tests/bench/ab_frames.py BUILD_A BUILD_B [--volume PATH --dims X Y Z
      --type T] [--iso V] [--method N] [--threads N] [--frames N]
      [--size S] [--turn DEG] [--a-param i:P=V ...] [--b-param f:P=V ...]

BUILD_* are build directories holding lib/libisocast.so (e.g. build/, or
a side build of another commit). The default volume is
../shared/data/vhm_hip_ct8.raw.gz at iso 40. --method takes the
ISC_METHOD_* number: 0 brute, 1 minmax, 2 parc, 3 isbs, 4 isbs-full.
--a-param/--b-param set a renderer parameter on one side only, by its
ISC_PARAM_* number (i: int, f: float), so one build against itself
compares two settings, e.g. `build build --b-param i:104=8` (node 8
against the default 4).
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))


def compile_side(build, out):
    lib = os.path.join(os.path.abspath(build), "lib")
    if not os.path.exists(os.path.join(lib, "libisocast.so")):
        sys.exit(f"ab_frames: no {lib}/libisocast.so")
    subprocess.run(["cc", "-O2", "-std=c99", "-D_GNU_SOURCE", "-I", os.path.join(REPO, "include"),
                    os.path.join(HERE, "ab_frames.c"), "-o", out, "-L", lib, "-lisocast",
                    f"-Wl,-rpath,{lib}", "-lz", "-lm"], check=True)


def main():
    ap = argparse.ArgumentParser(description="A/B frame times of two libisocast builds, in turn")
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--volume", default=os.path.join(REPO, "..", "shared", "data", "vhm_hip_ct8.raw.gz"))
    ap.add_argument("--dims", nargs=3, default=["512", "512", "400"])
    ap.add_argument("--type", default="uint8")
    ap.add_argument("--iso", default="40")
    ap.add_argument("--method", default="1")
    ap.add_argument("--threads", default="2")
    ap.add_argument("--frames", default="60")
    ap.add_argument("--size", default="256")
    ap.add_argument("--turn", default="5", help="degrees of azimuth per frame")
    ap.add_argument("--a-param", action="append", default=[])
    ap.add_argument("--b-param", action="append", default=[])
    o = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        exe = [os.path.join(tmp, "ab_a"), os.path.join(tmp, "ab_b")]
        compile_side(o.a, exe[0])
        compile_side(o.b, exe[1])
        a_to_b, b_to_a = os.pipe(), os.pipe()
        args = [o.volume, *o.dims, o.type, o.iso, o.method, o.threads, o.frames, o.size,
                f"turn={o.turn}"]
        pa = subprocess.Popen([exe[0], str(b_to_a[0]), str(a_to_b[1]), *args, *o.a_param],
                              pass_fds=(b_to_a[0], a_to_b[1]), stdout=subprocess.PIPE)
        pb = subprocess.Popen([exe[1], str(a_to_b[0]), str(b_to_a[1]), *args, *o.b_param],
                              pass_fds=(a_to_b[0], b_to_a[1]), stdout=subprocess.PIPE)
        os.close(a_to_b[0])
        os.close(a_to_b[1])
        os.write(b_to_a[1], b"t")  # A goes first
        os.close(b_to_a[0])
        os.close(b_to_a[1])
        out_a, out_b = pa.communicate()[0], pb.communicate()[0]
        if pa.returncode or pb.returncode:
            sys.exit(f"ab_frames: a side failed (exit status A {pa.returncode}, B {pb.returncode})")
    a = [float(x) for x in out_a.split()]
    b = [float(x) for x in out_b.split()]
    ratio = [y / x for x, y in zip(a, b)]
    print(f"iso {o.iso} method {o.method} threads {o.threads} {o.size}^2, {len(ratio)} frames: "
          f"A median {statistics.median(a):.3f} ms, B median {statistics.median(b):.3f} ms, "
          f"B/A per frame: median {statistics.median(ratio):.4f}, "
          f"quartiles {statistics.quantiles(ratio, n=4)[0]:.4f} to {statistics.quantiles(ratio, n=4)[2]:.4f}")


if __name__ == "__main__":
    main()
