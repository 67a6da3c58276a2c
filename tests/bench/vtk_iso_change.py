#!/usr/bin/python3
"""Time from an isovalue change to the new image, measured in VTK.

The VTK side of issue 5's comparison: how long VTK takes from a new isovalue
to the new picture existing in memory, by the classic route of extracting a
triangle mesh with Flying Edges and rasterising it with OpenGL. isocast ray
casts the surface directly, so it has nothing to extract; this script
gives the figure to set beside isocast's frame after an isovalue change.

Protocol (it mirrors `isocast bench`):
  * The volume is headerless raw (x fastest, little-endian, optionally
    gzip), voxel centres at world (i*sx, j*sy, k*sz).
  * The camera is isocast's orbit camera (src/cli/orbit.cpp): +z up, looking
    at the centre of the box of voxel centres from --azimuth (0 = eye on the
    -y side, turning toward +x at 90) and --elevation (toward +z), perspective
    --fovy, at the distance r / sin(half the narrower field of view) where r
    is half the box diagonal, near/far just around that sphere (1% margin).
    A headlight and one opaque surface colour (isocast's first-surface
    colour) on black.
  * "first": the first render of the fixed view at the first isovalue
    (extraction, then the render including GL context, shader and buffer
    set-up, and the read-back), reported apart.
  * Then --changes N isovalue changes cycling through --iso (A->B->A->...).
    For each change: (a) vtkFlyingEdges3D.Update() at the new value (normals
    on, so it is shaded like a ray caster's gradient shading; scalars off),
    (b) vtkRenderWindow.Render() (which uploads the new mesh and draws it)
    plus reading the RGBA pixels back into memory, and the total (a)+(b).
    Medians per target isovalue and over all changes.

Run with Debian's Python (/usr/bin/python3) and python3-vtk9:

  /usr/bin/python3 tests/bench/vtk_iso_change.py VOLUME.raw[.gz] \\
      --dims X Y Z --type uint8|int16 --iso A,B [--size 256x256] \\
      [--changes 7] [--json OUT.json] [--png OUT.png] [--install]

Exit status 3 (one line on stderr) when VTK cannot be used here: python3-vtk9
is not installed, or it needs an X server and xvfb-run is missing. With
--install, as root, the missing Debian packages are installed and the script
re-executes itself.

Offscreen rendering (found on Debian 12, python3-vtk9 9.1.0): Debian builds
VTK with the X11/GLX render window only (vtkXOpenGLRenderWindow; there is no
vtkEGLRenderWindow or vtkOSOpenGLRenderWindow in the build), so even with
SetOffScreenRendering(1) Render() aborts the process ("bad X server
connection") when DISPLAY is unset; it cannot be caught from Python. The
script therefore checks the render window class before rendering and, if it
is the X one and DISPLAY is unset, re-executes itself under `xvfb-run -a`
(package xvfb, with xauth). Inside Xvfb it still renders offscreen (into a
framebuffer object) with Mesa's llvmpipe, so no window is mapped.
"""

import argparse
import gzip
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time

PROG = "vtk_iso_change"
EXIT_NO_VTK = 3
DEBIAN_PACKAGES = ["python3-vtk9", "xvfb", "xauth"]
REEXEC_ENV = "VTK_ISO_CHANGE_UNDER_XVFB"
SURFACE_RGB = (1.0, 0.94, 0.86)  # isocast's colour for a lone surface


# --- command line -----------------------------------------------------------

def parse_args(argv):
    p = argparse.ArgumentParser(
        prog=PROG,
        description="VTK time from an isovalue change to the new image "
                    "(vtkFlyingEdges3D + OpenGL render + pixel read-back).")
    p.add_argument("volume", help="headerless raw volume, optionally .gz")
    p.add_argument("--dims", type=int, nargs=3, required=True, metavar=("X", "Y", "Z"))
    p.add_argument("--type", choices=["uint8", "int16"], required=True)
    p.add_argument("--spacing", type=float, nargs=3, default=[1.0, 1.0, 1.0],
                   metavar=("SX", "SY", "SZ"))
    p.add_argument("--iso", required=True, help="isovalues A,B[,C...] to cycle through")
    p.add_argument("--size", default="256x256", help="image size WxH (default 256x256)")
    p.add_argument("--changes", type=int, default=7, help="isovalue changes (default 7)")
    p.add_argument("--azimuth", type=float, default=30.0)
    p.add_argument("--elevation", type=float, default=20.0)
    p.add_argument("--fovy", type=float, default=30.0)
    p.add_argument("--json", help="write the results as JSON here")
    p.add_argument("--png", help="write the last frame as PNG here")
    p.add_argument("--install", action="store_true",
                   help="as root, apt-get install what is missing "
                        "(%s) and re-run" % " ".join(DEBIAN_PACKAGES))
    a = p.parse_args(argv)
    try:
        a.isovalues = [float(v) for v in a.iso.split(",") if v.strip()]
        w, h = a.size.lower().split("x")
        a.width, a.height = int(w), int(h)
    except ValueError:
        p.error("--iso takes numbers A,B,... and --size WxH")
    if len(a.isovalues) < 2:
        p.error("--iso needs at least two isovalues to change between")
    if a.width <= 0 or a.height <= 0 or a.changes < 1:
        p.error("--size and --changes must be positive")
    if min(a.dims) < 2:
        p.error("--dims must be at least 2 in every axis")
    return a


# --- getting VTK (and an X server if it needs one) --------------------------

def fail_unavailable(message):
    print("%s: %s" % (PROG, message), file=sys.stderr)
    sys.exit(EXIT_NO_VTK)


def apt_install(packages):
    """apt-get install packages (root only); True when it worked."""
    if os.geteuid() != 0 or not shutil.which("apt-get"):
        return False
    print("%s: apt-get install %s" % (PROG, " ".join(packages)), file=sys.stderr)
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    cmd = ["apt-get", "install", "-y", "--no-install-recommends"] + packages
    return subprocess.call(cmd, env=env, stdout=sys.stderr) == 0


def reexec(prefix=()):
    argv = list(prefix) + [sys.executable, os.path.abspath(sys.argv[0])] + sys.argv[1:]
    sys.stdout.flush()
    sys.stderr.flush()
    os.execvp(argv[0], argv)


def import_vtk(install):
    """The vtk modules this script uses, installing python3-vtk9 if asked."""
    try:
        import vtkmodules.all as vtk  # noqa: F401  (python3-vtk9)
        return vtk
    except ImportError:
        pass
    if install and apt_install(DEBIAN_PACKAGES):
        reexec()
    fail_unavailable("python3-vtk9 is not installed (apt-get install python3-vtk9)")


def ensure_display(vtk, install):
    """Re-exec under xvfb-run when VTK's only render window needs X and
    there is no DISPLAY (see the module docstring)."""
    window_class = vtk.vtkRenderWindow().GetClassName()
    display = os.environ.get("DISPLAY")
    if window_class != "vtkXOpenGLRenderWindow" or display:
        how = "offscreen FBO in %s" % window_class
        if display:
            how += " (DISPLAY=%s%s)" % (
                display, ", Xvfb via xvfb-run -a" if os.environ.get(REEXEC_ENV) else "")
        return how
    if os.environ.get(REEXEC_ENV):
        fail_unavailable("DISPLAY is still unset under xvfb-run")
    if not shutil.which("xvfb-run") and not (install and apt_install(["xvfb", "xauth"])):
        fail_unavailable("VTK needs an X server here and xvfb-run is missing "
                         "(apt-get install xvfb xauth)")
    os.environ[REEXEC_ENV] = "1"
    reexec(["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24"])


# --- the volume -------------------------------------------------------------

def read_raw(path, nbytes):
    """The file's bytes (gunzipped if it ends in .gz) in a bytearray."""
    buf = bytearray(nbytes)
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rb") as f:
        got = f.readinto(buf)
        if got != nbytes or f.read(1):
            sys.exit("%s: %s does not hold %d bytes (dims x type size)" % (PROG, path, nbytes))
    return buf


def make_image(vtk, buf, dims, vtype, spacing):
    """A vtkImageData sharing buf (zero-copy; the caller keeps buf alive)."""
    if vtype == "int16" and sys.byteorder == "big":
        import array
        a = array.array("h")
        a.frombytes(bytes(buf))
        a.byteswap()
        buf[:] = a.tobytes()
    n = dims[0] * dims[1] * dims[2]
    scalars = vtk.vtkUnsignedCharArray() if vtype == "uint8" else vtk.vtkShortArray()
    scalars.SetName("voxels")
    scalars.SetVoidArray(buf, n, 1)
    image = vtk.vtkImageData()
    image.SetDimensions(*dims)
    image.SetSpacing(*spacing)
    image.SetOrigin(0.0, 0.0, 0.0)
    image.GetPointData().SetScalars(scalars)
    return image


def load_volume(vtk, a):
    t0 = time.perf_counter()
    size = 1 if a.type == "uint8" else 2
    buf = read_raw(a.volume, a.dims[0] * a.dims[1] * a.dims[2] * size)
    t_read = time.perf_counter() - t0
    image = make_image(vtk, buf, a.dims, a.type, a.spacing)
    lo, hi = image.GetPointData().GetScalars().GetRange()
    return buf, image, {"read_s": t_read, "total_s": time.perf_counter() - t0,
                        "range": [lo, hi]}


# --- the camera (isocast's orbit camera) ------------------------------------

def orbit_camera(dims, spacing, azimuth, elevation, fovy, aspect):
    """eye, center, up, near, far as src/cli/orbit.cpp computes them."""
    from math import atan, cos, radians, sin, sqrt, tan
    hi = [(dims[i] - 1) * spacing[i] for i in range(3)]
    center = [0.5 * h for h in hi]
    r = 0.5 * sqrt(sum(h * h for h in hi)) or 0.5
    az, el = radians(azimuth), radians(elevation)
    direction = [cos(el) * sin(az), -cos(el) * cos(az), sin(el)]
    up = [-sin(el) * sin(az), sin(el) * cos(az), cos(el)]
    half_v = 0.5 * radians(fovy)
    half_h = atan(tan(half_v) * aspect)
    dist = r / sin(min(half_v, half_h))
    eye = [center[i] + dist * direction[i] for i in range(3)]
    margin = 0.01 * r
    far = max(dist + r + margin, r)
    near = max(dist - r - margin, far * 1e-4)
    return {"eye": eye, "center": center, "up": up, "near": near, "far": far,
            "fovy": fovy, "radius": r, "distance": dist}


# --- the VTK pipeline -------------------------------------------------------

class Scene:
    """Flying Edges -> mapper -> actor in an offscreen window, fixed camera."""

    def __init__(self, vtk, image, width, height, cam):
        self.vtk = vtk
        self.fe = vtk.vtkFlyingEdges3D()
        self.fe.SetInputData(image)
        self.fe.ComputeNormalsOn()
        self.fe.ComputeGradientsOff()
        self.fe.ComputeScalarsOff()
        self.fe.SetNumberOfContours(1)

        mapper = vtk.vtkPolyDataMapper()
        mapper.SetInputConnection(self.fe.GetOutputPort())
        mapper.ScalarVisibilityOff()
        actor = vtk.vtkActor()
        actor.SetMapper(mapper)
        actor.GetProperty().SetColor(*SURFACE_RGB)
        actor.GetProperty().SetInterpolationToGouraud()

        self.renderer = vtk.vtkRenderer()
        self.renderer.SetBackground(0.0, 0.0, 0.0)
        self.renderer.AddActor(actor)
        self.renderer.AutomaticLightCreationOff()
        light = vtk.vtkLight()
        light.SetLightTypeToHeadlight()
        self.renderer.AddLight(light)
        self.renderer.SetActiveCamera(self._camera(cam))

        self.window = vtk.vtkRenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetMultiSamples(0)
        self.window.SetSize(width, height)
        self.window.AddRenderer(self.renderer)
        self.width, self.height = width, height
        self.pixels = vtk.vtkUnsignedCharArray()

    def _camera(self, cam):
        c = self.vtk.vtkCamera()
        c.SetPosition(*cam["eye"])
        c.SetFocalPoint(*cam["center"])
        c.SetViewUp(*cam["up"])
        c.SetViewAngle(cam["fovy"])  # vertical, as isocast's fovy
        c.SetClippingRange(cam["near"], cam["far"])
        return c

    def extract(self, iso):
        """(a): Flying Edges at iso; returns seconds and triangles."""
        t0 = time.perf_counter()
        self.fe.SetValue(0, iso)
        self.fe.Update()
        dt = time.perf_counter() - t0
        return dt, self.fe.GetOutput().GetNumberOfPolys()

    def render_and_read(self):
        """(b): draw (uploading a new mesh) and read the RGBA pixels back."""
        t0 = time.perf_counter()
        self.window.Render()
        t1 = time.perf_counter()
        self.window.GetRGBACharPixelData(0, 0, self.width - 1, self.height - 1, 0,
                                         self.pixels)
        t2 = time.perf_counter()
        return t2 - t0, t2 - t1

    def frame(self, iso):
        extract_s, triangles = self.extract(iso)
        render_s, readback_s = self.render_and_read()
        return {"iso": iso, "triangles": triangles, "extract_s": extract_s,
                "render_s": render_s, "readback_s": readback_s,
                "total_s": extract_s + render_s}

    def covered_pixels(self):
        """Pixels not of the background (a check that the image is real)."""
        data = memoryview(self.pixels).cast("B").tobytes()
        return sum(1 for rgb in zip(data[0::4], data[1::4], data[2::4]) if any(rgb))

    def write_png(self, path):
        grab = self.vtk.vtkWindowToImageFilter()
        grab.SetInput(self.window)
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.Update()
        writer = self.vtk.vtkPNGWriter()
        writer.SetFileName(path)
        writer.SetInputConnection(grab.GetOutputPort())
        writer.Write()

    def gl_info(self):
        caps = self.window.ReportCapabilities() or ""
        info = {}
        for key, label in (("vendor", "OpenGL vendor string:"),
                           ("renderer", "OpenGL renderer string:"),
                           ("version", "OpenGL version string:")):
            for line in caps.splitlines():
                if line.startswith(label):
                    info[key] = line[len(label):].strip()
        # Mesa's llvmpipe rasterises with LP_NUM_THREADS threads (default: all cores).
        info["LP_NUM_THREADS"] = os.environ.get("LP_NUM_THREADS")
        return info


# --- measuring and reporting ------------------------------------------------

def change_sequence(isovalues, changes):
    """Targets of the changes after a first frame at isovalues[0]."""
    return [isovalues[(i + 1) % len(isovalues)] for i in range(changes)]


def medians(frames):
    keys = ("extract_s", "render_s", "readback_s", "total_s", "triangles")
    return {k: statistics.median(f[k] for f in frames) for k in keys}


def summarise(frames, isovalues):
    rows = []
    for iso in isovalues:
        mine = [f for f in frames if f["iso"] == iso]
        if mine:
            rows.append(dict(iso=iso, changes=len(mine), **medians(mine)))
    return rows, medians(frames)


def smp_info(vtk):
    smp = vtk.vtkSMPTools
    backend = smp.GetBackend() if hasattr(smp, "GetBackend") else None
    return {"backend": backend, "threads": smp.GetEstimatedNumberOfThreads()}


def debian_version(package):
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f", "${Version}", package],
                             capture_output=True, text=True, check=True)
        return out.stdout.strip() or None
    except (OSError, subprocess.CalledProcessError):
        return None


def ms(seconds):
    return "%9.1f" % (1000.0 * seconds)


def print_table(res):
    v = res["volume"]
    print("VTK %s (python3-vtk9 %s), Python %s, %s, SMP %s x%d"
          % (res["vtk_version"], res["debian_python3_vtk9"], res["python_version"],
             res["opengl"].get("renderer", "?"), res["smp"]["backend"],
             res["smp"]["threads"]))
    print("%s  %dx%dx%d %s, load %.2f s; %dx%d image, %s"
          % (os.path.basename(v["path"]), *v["dims"], v["type"], res["load"]["total_s"],
             res["width"], res["height"], res["offscreen"]))
    f = res["first"]
    print("first render (iso %g, incl. GL set-up): extract %.1f ms, render+read %.1f ms, "
          "total %.1f ms, %d triangles"
          % (f["iso"], 1e3 * f["extract_s"], 1e3 * f["render_s"], 1e3 * f["total_s"],
             f["triangles"]))
    print("medians over %d isovalue changes (render includes upload and read-back):"
          % len(res["changes"]))
    print("%10s %7s %11s %9s %9s %9s %9s"
          % ("iso", "changes", "triangles", "extract", "render", "(read)", "total"))
    for r in res["per_iso"] + [dict(res["overall"], iso="all", changes=len(res["changes"]))]:
        iso = r["iso"] if isinstance(r["iso"], str) else "%g" % r["iso"]
        print("%10s %7d %11d %s %s %s %s  ms"
              % (iso, r["changes"], r["triangles"], ms(r["extract_s"]), ms(r["render_s"]),
                 ms(r["readback_s"]), ms(r["total_s"])))


def main(argv):
    a = parse_args(argv)
    vtk = import_vtk(a.install)
    offscreen = ensure_display(vtk, a.install)

    loadavg_start = os.getloadavg()  # the machine is shared: record how busy it was
    buf, image, load = load_volume(vtk, a)
    cam = orbit_camera(a.dims, a.spacing, a.azimuth, a.elevation, a.fovy,
                       a.width / float(a.height))
    scene = Scene(vtk, image, a.width, a.height, cam)

    first = scene.frame(a.isovalues[0])
    frames = [scene.frame(iso) for iso in change_sequence(a.isovalues, a.changes)]
    per_iso, overall = summarise(frames, a.isovalues)
    covered = scene.covered_pixels()
    if a.png:
        scene.write_png(a.png)

    res = {
        "tool": PROG,
        "vtk_version": vtk.vtkVersion.GetVTKVersion(),
        "debian_python3_vtk9": debian_version("python3-vtk9"),
        "python_version": platform.python_version(),
        "python_executable": sys.executable,
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "loadavg_start": loadavg_start,
        "loadavg_end": os.getloadavg(),
        "opengl": scene.gl_info(),
        "offscreen": offscreen,
        "smp": smp_info(vtk),
        # The path as given (relative in make study): no machine paths in results.
        "volume": {"path": a.volume, "dims": a.dims, "type": a.type,
                   "spacing": a.spacing, "bytes": len(buf), "range": load["range"]},
        "load": {"read_s": load["read_s"], "total_s": load["total_s"]},
        "width": a.width, "height": a.height,
        "camera": dict(cam, azimuth=a.azimuth, elevation=a.elevation),
        "isovalues": a.isovalues,
        "first": first,
        "changes": frames,
        "per_iso": per_iso,
        "overall": overall,
        "last_frame_covered_pixels": covered,
        "notes": "per change: extract_s = vtkFlyingEdges3D.Update (normals on, scalars "
                 "off); render_s = vtkRenderWindow.Render (mesh upload + draw) plus "
                 "GetRGBACharPixelData, readback_s is that read-back alone; total_s = "
                 "extract_s + render_s. first = the first frame at isovalues[0], "
                 "including GL context and shader set-up.",
    }
    print_table(res)
    if a.json:
        with open(a.json, "w") as out:
            json.dump(res, out, indent=2)
            out.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
