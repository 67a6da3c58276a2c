#!/usr/bin/env python3
"""Regenerates the seed corpora in fuzz/corpus/ (deterministic).

capi_sequence and traverse_diff read structured values from the front of
the input (fuzz/fuzz_data.h), so seeds are bytes from a fixed-seed PRNG of
a few lengths: each is a valid program. The seed-v3-* ones of
capi_sequence begin with its v0.3 marker "v3" (several isosurfaces,
clipping, host depth, picks); traverse_diff reads its v0.3 state from the
bytes after the older ones, which the longer seeds have. file_readers seeds are real small
files behind their selector byte (fuzz_file_readers.cpp): a raw and a
gzip volume, gzip in memory, PNGs of several colour types, PFMs, type
names, round trips; plus truncated and corrupted copies.

Usage: python3 fuzz/make_seeds.py   (from the repository root)
"""
import gzip
import os
import random
import struct
import zlib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")


def write(target, name, data):
    d = os.path.join(ROOT, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def png(width, height, color_type, bit_depth, rows, palette=None, trns=None):
    def chunk(kind, body):
        c = struct.pack(">I", len(body)) + kind + body
        return c + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    raw = b"".join(b"\x00" + r for r in rows)
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
    if palette:
        out += chunk(b"PLTE", palette)
    if trns:
        out += chunk(b"tRNS", trns)
    return out + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def volume_header(dims, vtype):
    # fuzz_file_readers.cpp: per dim a non-zero byte then 1 + b % 64; type b % 4.
    return b"".join(bytes([1, d - 1]) for d in dims) + bytes([vtype])


def main():
    rng = random.Random(20261213)
    for target, lengths in (("capi_sequence", (16, 48, 96, 160, 256, 400, 700)),
                            ("traverse_diff", (12, 40, 80, 140, 256, 400))):
        n = 0
        for length in lengths:
            for _ in range(4):
                write(target, "seed-%02d" % n, bytes(rng.randrange(256) for _ in range(length)))
                n += 1

    # v0.3 programs (their own generator, so the seeds above stay as they are).
    v3 = random.Random(20261214)
    for n, length in enumerate((64, 160, 300, 500, 700, 1000, 1400, 2000)):
        write("capi_sequence", "seed-v3-%02d" % n,
              b"v3" + bytes(v3.randrange(256) for _ in range(length)))

    t = "file_readers"
    vol = bytes(rng.randrange(256) for _ in range(4 * 3 * 2))
    write(t, "raw-ok", b"\x00" + volume_header((4, 3, 2), 0) + vol)
    write(t, "raw-short", b"\x00" + volume_header((4, 3, 2), 0) + vol[:-1])
    write(t, "raw-long", b"\x00" + volume_header((4, 3, 2), 0) + vol + b"\x00")
    vol16 = bytes(rng.randrange(256) for _ in range(5 * 2 * 2 * 2))
    write(t, "raw-int16", b"\x00" + volume_header((5, 2, 2), 1) + vol16)
    gz = gzip.compress(vol, mtime=0)
    write(t, "gz-ok", b"\x01" + volume_header((4, 3, 2), 0) + gz)
    write(t, "gz-truncated", b"\x01" + volume_header((4, 3, 2), 0) + gz[:-5])
    write(t, "gz-two-members", b"\x01" + volume_header((4, 3, 1), 0) + gzip.compress(vol[:6], mtime=0)
          + gzip.compress(vol[6:12], mtime=0))
    write(t, "gz-garbage", b"\x01" + volume_header((4, 3, 2), 0) + b"\x1f\x8b\x08garbage")
    write(t, "mem-gz", b"\x02\x01" + struct.pack("<H", len(vol)) + gz)
    write(t, "mem-gz-bad-crc", b"\x02\x01" + struct.pack("<H", len(vol)) + gz[:-8] + b"\0" * 8)
    rgba = [bytes(rng.randrange(256) for _ in range(3 * 4)) for _ in range(2)]
    grey = [bytes(rng.randrange(256) for _ in range(3)) for _ in range(2)]
    pal = [bytes(rng.randrange(4) for _ in range(3)) for _ in range(2)]
    rgb16 = [bytes(rng.randrange(256) for _ in range(3 * 6)) for _ in range(2)]
    images = {
        "png-rgba": png(3, 2, 6, 8, rgba),
        "png-grey": png(3, 2, 0, 8, grey),
        "png-palette": png(3, 2, 3, 8, pal, palette=bytes(range(12)), trns=b"\x00\x80"),
        "png-rgb16": png(3, 2, 2, 16, rgb16),
    }
    for name, data in images.items():
        write(t, "mem-" + name, b"\x03" + data)
        write(t, "file-" + name, b"\x04" + data)
    write(t, "mem-png-truncated", b"\x03" + images["png-rgba"][:40])
    write(t, "mem-png-huge-ihdr", b"\x03" + png(1 << 30, 1 << 30, 6, 8, [b""])[:33])
    floats = struct.pack("<6f", 0.0, 1.5, float("inf"), -2.0, 1e-40, 3.0)
    write(t, "pfm-ok", b"\x05" + b"Pf\n3 2\n-1.0\n" + floats)
    write(t, "pfm-big-endian", b"\x05" + b"Pf\n3 2\n1.0\n" + struct.pack(">6f", 1, 2, 3, 4, 5, 6))
    write(t, "pfm-short", b"\x05" + b"Pf\n3 2\n-1.0\n" + floats[:-2])
    write(t, "pfm-huge", b"\x05" + b"Pf\n4294967296 4294967296\n-1.0\n" + floats)
    write(t, "pfm-negative", b"\x05" + b"Pf\n-1 -1\n-1.0\n" + floats)
    write(t, "pfm-colour", b"\x05" + b"PF\n1 1\n-1.0\n" + floats[:12])
    write(t, "names", b"\x06\x05int16" + bytes(rng.randrange(256) for _ in range(40)))
    write(t, "names-float", b"\x06\x07float32" + bytes(rng.randrange(256) for _ in range(40)))
    write(t, "round-trip", b"\x07" + bytes(rng.randrange(256) for _ in range(300)))


if __name__ == "__main__":
    main()
