#!/usr/bin/env python3
"""Make tests/data/vhf_head_ct_half.raw.gz (+ .txt) from the shared CT head.

Standard library only (Python 3.8+).  Reads the 256x256x234 int16 Visible
Human Female head CT (Hounsfield units, 1 mm voxels), averages each 2x2x2
block of voxels into one (the mean rounded to the nearest integer, ties to
even, as Python's round() does) and writes a 128x128x117 int16 little-endian
headerless raw file with 2 mm spacing, gzip level 9 with a zero timestamp
(so the .gz is reproducible byte for byte with the same zlib), plus the
sidecar NAME.txt in the style of ../shared/data/*.txt.

Usage, from the repository root:

    python3 tests/data/make_sample.py [SRC.raw.gz] [OUT_DIR]

    SRC      default: ../shared/data/vhf_head_ct.raw.gz
    OUT_DIR  default: the folder of this script (tests/data)

The script checks the source's sha256 against the one recorded in the
shared sidecar, and prints the fraction of voxels above the checked skin
(-500 HU) and bone (400 HU) isovalues.
"""
import array
import gzip
import hashlib
import os
import sys

SRC_DIMS = (256, 256, 234)
SRC_SHA256 = 'fa8bb814146748603019f1a3b0e59947b30d2ccd316cd756fdcf6338ece78187'
NAME = 'vhf_head_ct_half'
ISO_SKIN = -500
ISO_BONE = 400


def downsample2(src, dims):
    """2x2x2 box mean of an int16 array in x-fastest order."""
    nx, ny, nz = dims
    mx, my, mz = nx // 2, ny // 2, nz // 2
    out = array.array('h')
    for z in range(mz):
        for y in range(my):
            acc = [0] * mx
            for dz in (0, 1):
                for dy in (0, 1):
                    b = ((2 * z + dz) * ny + 2 * y + dy) * nx
                    row = src[b:b + 2 * mx]
                    ev = row[0::2]
                    od = row[1::2]
                    for i in range(mx):
                        acc[i] += ev[i] + od[i]
            out.extend(round(s / 8) for s in acc)
    return out, (mx, my, mz)


def summarize(data, nbins=32):
    hist = {}
    for v in data:
        hist[v] = hist.get(v, 0) + 1
    keys = sorted(hist)
    total = len(data)
    lo, hi = keys[0], keys[-1]
    want = [1, 5, 25, 50, 75, 95, 99, 99.9]
    pct, acc, wi = {}, 0, 0
    for k in keys:
        acc += hist[k]
        while wi < len(want) and acc >= total * want[wi] / 100.0:
            pct[want[wi]] = k
            wi += 1
    width = max(1, (hi - lo + nbins) // nbins)
    bins = {}
    for k in keys:
        b = (k - lo) // width
        bins[b] = bins.get(b, 0) + hist[k]
    lines = []
    for b in range((hi - lo) // width + 1):
        c = bins.get(b, 0)
        a = lo + b * width
        lines.append('%10d..%-10d %10d %6.2f%%' % (a, a + width - 1, c,
                                                   100.0 * c / total))
    return lo, hi, pct, lines


def main(argv):
    here = os.path.dirname(os.path.abspath(__file__))
    src_path = argv[1] if len(argv) > 1 else os.path.join(
        here, '..', '..', '..', 'shared', 'data', 'vhf_head_ct.raw.gz')
    out_dir = argv[2] if len(argv) > 2 else here
    if not os.path.exists(src_path):
        sys.exit('make_sample.py: %s not found (pass the path of '
                 'vhf_head_ct.raw.gz)' % src_path)

    with gzip.open(src_path, 'rb') as f:
        raw = f.read()
    digest = hashlib.sha256(raw).hexdigest()
    if digest != SRC_SHA256:
        sys.exit('make_sample.py: %s: sha256 %s, expected %s'
                 % (src_path, digest, SRC_SHA256))
    src = array.array('h')
    src.frombytes(raw)
    if sys.byteorder == 'big':
        src.byteswap()
    assert len(src) == SRC_DIMS[0] * SRC_DIMS[1] * SRC_DIMS[2]

    out, dims = downsample2(src, SRC_DIMS)
    le = array.array('h', out)
    if sys.byteorder == 'big':
        le.byteswap()
    out_raw = le.tobytes()
    out_sha = hashlib.sha256(out_raw).hexdigest()

    gz_path = os.path.join(out_dir, NAME + '.raw.gz')
    with open(gz_path, 'wb') as f:
        with gzip.GzipFile(filename=NAME + '.raw', mode='wb', compresslevel=9,
                           fileobj=f, mtime=0) as g:
            g.write(out_raw)

    lo, hi, pct, bins = summarize(out)
    n = len(out)
    skin = sum(1 for v in out if v > ISO_SKIN) / n
    bone = sum(1 for v in out if v > ISO_BONE) / n
    lines = [
        'name: %s' % NAME,
        'file: %s.raw.gz   (gzip-compressed; gunzip gives the headerless raw '
        'file whose sha256 is below)' % NAME,
        'dims: %d %d %d   (x y z; x varies fastest, then y, then z; no header)'
        % dims,
        'type: int16 little-endian',
        'spacing: 2 2 2   (mm)',
        'bytes: %d' % len(out_raw),
        'sha256: %s' % out_sha,
        'description: Visible Human Female (NLM Visible Human Project) CT of '
        'head and neck, the project\'s shipped sample: ../shared/data/'
        'vhf_head_ct (256x256x234, 1 mm) box-downsampled 2x2x2',
        'modality: CT; values are Hounsfield units (means of 8 HU voxels); '
        '-1024 fills the air and the corners outside the scan circle',
        'orientation: x: patient right to left; y: anterior to posterior (face '
        'at low y); z: inferior to superior (z=0 neck/shoulder level, z=116 '
        'the vertex)',
        'made_from: vhf_head_ct.raw.gz, sha256 of its raw %s' % SRC_SHA256,
        'made_by: python3 tests/data/make_sample.py '
        '../shared/data/vhf_head_ct.raw.gz tests/data   (2x2x2 box mean, '
        'rounded to nearest, ties to even; gzip level 9, mtime 0)',
        'source: GitHub TheFlyingPiano99/HomebrewGraphicsEngine at commit '
        '72d0e4937b388084ad2530b22926b47a7c3150d2 (files deleted in later '
        'commits), path Resources/Textures/Head/vhf.1501.dcm .. vhf.1734.dcm, '
        'converted by ../shared/data/convert_volume.py (see '
        '../shared/data/vhf_head_ct.txt)',
        'license: U.S. National Library of Medicine Visible Human Project '
        'data. NLM distributed VHP images under a free license agreement that '
        'requires acknowledging NLM and the Visible Human Project as the '
        'source; the hosting repository (MIT-licensed engine code) states no '
        'terms for the data. Check current NLM terms before redistributing '
        'outside the project',
        'acknowledgement: Data courtesy of the Visible Human Project of the '
        'U.S. National Library of Medicine.',
        'iso_skin: %d HU (checked: %.2f%% of voxels above it, 35.55%% in the '
        'full-resolution volume; first-hit renders along y and x '
        '(convert_volume.py preview) show face, ears and scalp)'
        % (ISO_SKIN, 100 * skin),
        'iso_bone: %d HU (checked: %.2f%% of voxels above it, 3.53%% in the '
        'full-resolution volume; first-hit renders show the whole skull, '
        'jaw and cervical spine)' % (ISO_BONE, 100 * bone),
        'value_range: %d .. %d' % (lo, hi),
        'percentiles: ' + '  '.join('p%g=%s' % (k, v)
                                    for k, v in sorted(pct.items())),
        'histogram (value range, count, percent):',
    ] + ['  ' + b for b in bins]
    txt_path = os.path.join(out_dir, NAME + '.txt')
    with open(txt_path, 'w') as f:
        f.write('\n'.join(lines) + '\n')

    print('wrote %s (%d bytes compressed, %d raw, sha256 %s)'
          % (gz_path, os.path.getsize(gz_path), len(out_raw), out_sha))
    print('wrote %s' % txt_path)
    print('value range %d .. %d; above %d HU: %.2f%%; above %d HU: %.2f%%'
          % (lo, hi, ISO_SKIN, 100 * skin, ISO_BONE, 100 * bone))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
