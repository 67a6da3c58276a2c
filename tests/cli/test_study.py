#!/usr/bin/env python3
"""`isocast study` on the generated scenes (no shared data needed).

    test_study.py ISOCAST

Runs the accuracy grid on ml64 and shell at a small size and checks the CSV
against what must hold whatever the machine's speed: the reference setting
(exact, minmax) and brute force exact match the reference exactly, the
shipped default is flagged once per scene with the library's defaults, a
step of 2 voxels misses part of the one-voxel shell (so the hole metric
can fail), and depth errors shrink from sample to secant:2 at step 1/2.
Also: bad flags exit 2 with one line, and --no-charts keeps the gnuplot
data and scripts without drawing.
"""
import csv
import os
import subprocess
import sys
import tempfile


class Failure(Exception):
    pass


def expect(cond, message):
    if not cond:
        raise Failure(message)


def run(exe, *args):
    return subprocess.run([exe, "study", *args], capture_output=True, text=True, timeout=600)


def check_bad_flags(exe, out):
    for bad in (["--bogus"], ["--scenes", "nope"], ["--frames", "0"],
                ["--accuracy-only", "--scaling-only"]):
        p = run(exe, *bad, "--out", out)
        lines = p.stderr.strip().splitlines()
        expect(p.returncode == 2, "study %s: exit %d, want 2" % (bad, p.returncode))
        expect(len(lines) == 1 and lines[0].startswith("isocast: error: "),
               "study %s: stderr %r" % (bad, p.stderr))


def rows_by(rows, **want):
    return [r for r in rows if all(r[k] == v for k, v in want.items())]


def check_grid(exe, out):
    p = run(exe, "--quick", "--accuracy-only", "--scenes", "ml64,shell", "--size", "48x40",
            "--frames", "2", "--no-charts", "--out", out)
    expect(p.returncode == 0, "study failed: %s %s" % (p.stdout[-2000:], p.stderr))
    with open(os.path.join(out, "study.csv")) as f:
        rows = list(csv.DictReader(f))
    expect(rows, "study.csv has no rows")
    for key in ("median_ms", "depth_err_p99_vox", "hole_fraction", "extra_fraction", "psnr_db",
                "pareto_joint", "is_default"):
        expect(key in rows[0], "study.csv lacks column %s" % key)
    scenes = {r["scene"] for r in rows}
    expect(scenes == {"ml64", "shell"}, "scenes %r" % scenes)
    for scene in scenes:
        mine = rows_by(rows, scene=scene)
        expect(all(r["width"] == "48" and r["height"] == "40" for r in mine), "size not kept")
        default = rows_by(mine, is_default="1")
        expect(len(default) == 1, "%s: %d default rows" % (scene, len(default)))
        expect(default[0]["method"] == "minmax" and default[0]["isect"] == "exact",
               "%s: default row %s %s" % (scene, default[0]["method"], default[0]["isect"]))
        ref_hits = int(default[0]["ref_hit_pixels"])
        expect(ref_hits > 0, "%s: the reference hits nothing" % scene)
        for method in ("minmax", "brute"):
            exact = rows_by(mine, method=method, isect="exact")
            expect(exact, "%s: no %s exact row" % (scene, method))
            r = exact[0]
            expect(float(r["depth_err_max_vox"]) == 0 and r["holes"] == "0" and
                   r["extras"] == "0" and r["psnr_db"] == "inf",
                   "%s: %s exact differs from the reference: %r" % (scene, method, r))
        for r in mine:
            expect(0 <= float(r["hole_fraction"]) <= 1 and float(r["depth_err_p99_vox"]) >= 0,
                   "%s: metric out of range: %r" % (scene, r))
    shell_coarse = rows_by(rows, scene="shell", method="minmax", isect="sample", step="2")
    expect(shell_coarse and int(shell_coarse[0]["holes"]) > 0,
           "a 2-voxel step shows the whole one-voxel shell: %r" % shell_coarse)
    fine = {m: rows_by(rows, scene="ml64", method="minmax", isect=m, step="0.5")
            for m in ("sample", "secant:2")}
    expect(all(fine.values()), "ml64 step 0.5 rows missing")
    expect(float(fine["secant:2"][0]["depth_err_mean_vox"]) <
           float(fine["sample"][0]["depth_err_mean_vox"]),
           "secant:2 is not more accurate than sample at step 0.5")
    for name in ("pareto_depth", "pareto_holes"):
        for ext in (".dat", ".gp"):
            expect(os.path.getsize(os.path.join(out, name + ext)) > 0, name + ext + " empty")
        expect(not os.path.exists(os.path.join(out, name + ".png")),
               "--no-charts drew " + name + ".png")


def main():
    exe = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        try:
            check_bad_flags(exe, os.path.join(tmp, "bad"))
            check_grid(exe, os.path.join(tmp, "grid"))
        except Failure as e:
            print("FAIL:", e)
            return 1
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
