#!/usr/bin/env python3
"""The C ABI from a second language: Python ctypes renders a sphere.

Usage: test_ctypes.py PATH/TO/libisocast.so
Declares the public structs by hand (as any FFI user would), creates a
float32 sphere distance field, renders it through isc_renderer_render and
checks that the centre pixel hits at the depth the geometry predicts, that
the corners miss, and that bad input gets a status and a message.
Exits non-zero on failure.
"""
import ctypes as C
import math
import sys

lib = C.CDLL(sys.argv[1])

ISC_OK, ISC_ERROR_INVALID_ARGUMENT = 0, 2
ISC_VOXEL_FLOAT32 = 4
ISC_DEPTH_EYE = 1
ISC_PARAM_INTERSECT, ISC_INTERSECT_EXACT = 101, 3


class VolumeDesc(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("type", C.c_int),
                ("data", C.c_void_p), ("data_bytes", C.c_uint64),
                ("dims", C.c_uint64 * 3), ("strides", C.c_int64 * 3),
                ("spacing", C.c_double * 3), ("origin", C.c_double * 3),
                ("index_to_world", C.c_double * 16),
                ("rescale_slope", C.c_double), ("rescale_intercept", C.c_double),
                ("flags", C.c_uint32), ("max_voxels", C.c_uint64)]


class Camera(C.Structure):
    _fields_ = [("view", C.c_double * 16), ("projection", C.c_double * 16)]


class Iso(C.Structure):
    _fields_ = [("value", C.c_float), ("rgba", C.c_float * 4)]


class Buffers(C.Structure):
    _fields_ = [("struct_size", C.c_uint32), ("rgba", C.POINTER(C.c_uint8)),
                ("rgba_pitch", C.c_size_t), ("depth", C.POINTER(C.c_float)),
                ("depth_pitch", C.c_size_t), ("depth_mode", C.c_int32),
                ("flags", C.c_uint32)]


lib.isc_volume_create.restype = C.c_void_p
lib.isc_renderer_create.restype = C.c_void_p
lib.isc_last_error_message.restype = C.c_char_p
lib.isc_renderer_error_message.restype = C.c_char_p
lib.isc_version_number.restype = C.c_uint
for f in ("isc_volume_destroy", "isc_renderer_destroy"):
    getattr(lib, f).argtypes = [C.c_void_p]
lib.isc_renderer_set_camera.argtypes = [C.c_void_p, C.POINTER(Camera)]
lib.isc_renderer_set_isosurfaces.argtypes = [C.c_void_p, C.POINTER(Iso), C.c_uint32]
lib.isc_renderer_set_int.argtypes = [C.c_void_p, C.c_int, C.c_int32]
lib.isc_renderer_render.argtypes = [C.c_void_p, C.c_void_p, C.POINTER(Buffers), C.c_void_p]
lib.isc_renderer_error_message.argtypes = [C.c_void_p]
lib.isc_camera_look_at.argtypes = [C.POINTER(Camera)] + [C.POINTER(C.c_double)] * 3 + [C.c_double] * 4

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


check(lib.isc_version_number() >= 100, "isc_version_number")

n, radius = 32, 10.0
c = (n - 1) / 2.0
voxels = (C.c_float * (n * n * n))()
for k in range(n):
    for j in range(n):
        for i in range(n):
            voxels[i + n * (j + n * k)] = math.sqrt((i - c) ** 2 + (j - c) ** 2 + (k - c) ** 2)

desc = VolumeDesc()
lib.isc_volume_desc_init(C.byref(desc))
check(desc.struct_size == C.sizeof(VolumeDesc), "struct layout matches the header")
desc.type = ISC_VOXEL_FLOAT32
desc.data = C.cast(voxels, C.c_void_p)
desc.data_bytes = C.sizeof(voxels)
desc.dims[:] = [n, n, n]
vol = lib.isc_volume_create(C.byref(desc))
check(bool(vol), "isc_volume_create: " + lib.isc_last_error_message().decode())

bad = VolumeDesc()
lib.isc_volume_desc_init(C.byref(bad))
bad.type = ISC_VOXEL_FLOAT32
bad.dims[:] = [n, n, n]
check(not lib.isc_volume_create(C.byref(bad)), "NULL data is refused")
check(lib.isc_last_status() == ISC_ERROR_INVALID_ARGUMENT, "status of the refused create")
check(b"NULL" in lib.isc_last_error_message(), "message names the problem")

w = h = 33
r = lib.isc_renderer_create(w, h)
cam = Camera()
eye = (C.c_double * 3)(c, c - 60.0, c)
ctr = (C.c_double * 3)(c, c, c)
up = (C.c_double * 3)(0.0, 0.0, 1.0)
check(lib.isc_camera_look_at(C.byref(cam), eye, ctr, up, 30.0, 1.0, 1.0, 200.0) == ISC_OK, "look_at")
check(lib.isc_renderer_set_camera(r, C.byref(cam)) == ISC_OK, "set_camera")
surf = Iso(radius, (C.c_float * 4)(1.0, 1.0, 1.0, 1.0))
check(lib.isc_renderer_set_isosurfaces(r, C.byref(surf), 1) == ISC_OK, "set_isosurfaces")
check(lib.isc_renderer_set_int(r, ISC_PARAM_INTERSECT, ISC_INTERSECT_EXACT) == ISC_OK, "exact mode")
check(lib.isc_renderer_set_int(r, 12345, 1) == ISC_ERROR_INVALID_ARGUMENT, "unknown parameter")
check(b"unknown parameter" in lib.isc_renderer_error_message(r), "renderer message")

rgba = (C.c_uint8 * (w * h * 4))()
depth = (C.c_float * (w * h))()
fb = Buffers()
lib.isc_frame_buffers_init(C.byref(fb))
fb.rgba = C.cast(rgba, C.POINTER(C.c_uint8))
fb.rgba_pitch = w * 4
fb.depth = C.cast(depth, C.POINTER(C.c_float))
fb.depth_pitch = w * 4
fb.depth_mode = ISC_DEPTH_EYE
check(lib.isc_renderer_render(r, vol, C.byref(fb), None) == ISC_OK,
      "render: " + lib.isc_renderer_error_message(r).decode())
centre = depth[(h // 2) * w + w // 2]
# The trilinear interpolant of a distance field bulges by up to ~0.03 voxel
# between voxels; tests/analytic holds the exact comparisons.
check(abs(centre - (60.0 - radius)) < 0.05, "centre depth %r, expected %r" % (centre, 60.0 - radius))
check(rgba[((h // 2) * w + w // 2) * 4 + 3] == 255, "centre pixel opaque")
check(math.isinf(depth[0]) and rgba[3] == 0, "corner misses")

lib.isc_renderer_destroy(r)
lib.isc_volume_destroy(vol)
lib.isc_volume_destroy(None)
print("%d passed, %d failed" % (1 if not failures else 0, len(failures)))
sys.exit(1 if failures else 0)
