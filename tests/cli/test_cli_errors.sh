#!/usr/bin/env bash
# Hostile input to the CLI (issue 6): truncated and over-long files, wrong
# dims, garbage and truncated gzip, huge declared sizes, bad types, and
# unwritable outputs. Each must exit with status 2, print exactly one line
# "isocast: error: ..." on stderr, and leave no output file behind (not
# even the outputs that could have been written).
#
#   tests/cli/test_cli_errors.sh path/to/isocast
set -u
isocast=${1:?usage: test_cli_errors.sh ISOCAST}
isocast="$(cd "$(dirname "$isocast")" && pwd)/$(basename "$isocast")"
work=$(mktemp -d "${TMPDIR:-/tmp}/isc_cli_errors.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1

# A 24^3 uint8 ball (13824 bytes) and its gzip.
python3 - <<'PY'
import gzip
n = 24
b = bytes(max(0, min(255, int(200 - 20 * ((i - 11.5) ** 2 + (j - 11.2) ** 2 + (k - 11.7) ** 2) ** 0.5)))
          for k in range(n) for j in range(n) for i in range(n))
open("vol.raw", "wb").write(b)
open("vol.raw.gz", "wb").write(gzip.compress(b, mtime=0))
open("short.raw", "wb").write(b[:1000])
open("long.raw", "wb").write(b + b"\0")
g = gzip.compress(b, mtime=0)
open("cut.raw.gz", "wb").write(g[: len(g) // 2])
open("crc.raw.gz", "wb").write(g[:-8] + b"\0" * 8)
open("garbage.raw.gz", "wb").write(b"\x1f\x8b\x08garbage")
open("notgz.raw.gz", "wb").write(b)
open("tiny.raw.gz", "wb").write(gzip.compress(b"abc", mtime=0))
# After the gzip data: garbage, zeros then garbage, a member too many; and
# what gzip accepts: two members, zero padding.
open("trail.raw.gz", "wb").write(g + b"garbage")
open("zerotrail.raw.gz", "wb").write(g + b"\0" * 700 + b"x")
open("extra.raw.gz", "wb").write(g + gzip.compress(b"x", mtime=0))
open("members.raw.gz", "wb").write(gzip.compress(b[:5000], mtime=0) + gzip.compress(b[5000:], mtime=0))
open("padded.raw.gz", "wb").write(g + b"\0" * 700)
# Host depth (PFM) for a 16x16 image: good, and hostile.
import struct
def pfm(w, h, values, scale=b"-1.0"):
    return b"Pf\n%d %d\n%s\n" % (w, h, scale) + struct.pack("<%df" % len(values), *values)
good = pfm(16, 16, [50.0] * 256)
open("depth_ok.pfm", "wb").write(good)
open("depth_cut.pfm", "wb").write(good[:-100])
open("depth_long.pfm", "wb").write(good + b"\0")
open("depth_huge.pfm", "wb").write(b"Pf\n200000 200000\n-1.0\n" + b"\0" * 16)
open("depth_wrap.pfm", "wb").write(b"Pf\n-1 -1\n-1.0\n" + b"\0" * 16)
open("depth_size.pfm", "wb").write(pfm(16, 15, [50.0] * 240))
open("depth_colour.pfm", "wb").write(b"PF\n16 16\n-1.0\n" + b"\0" * (16 * 16 * 12))
open("depth_garbage.pfm", "wb").write(b"Pf\nsixteen 16\n-1.0\n")
open("depth_scale.pfm", "wb").write(pfm(16, 16, [50.0] * 256, b"nan"))
open("depth_negative.pfm", "wb").write(pfm(16, 16, [50.0] * 255 + [-2.0]))
PY
mkdir adir
ok="--dims 24 24 24 --type uint8 --iso 100 --size 16x16"
fails=0
passes=0

expect_error() {  # name, then the arguments after "isocast render"
  local name=$1
  shift
  rm -f out.png out.pfm out.json
  "$isocast" render "$@" >stdout.txt 2>stderr.txt
  local rc=$? lines
  lines=$(wc -l <stderr.txt)
  local bad=""
  [ "$rc" -eq 2 ] || bad="$bad exit status $rc (want 2);"
  [ "$lines" -eq 1 ] || bad="$bad $lines stderr lines (want 1);"
  grep -q '^isocast: error: ' stderr.txt || bad="$bad no 'isocast: error:' line;"
  for f in out.png out.pfm out.json; do [ -e "$f" ] && bad="$bad left $f behind;"; done
  if ls .*.tmp* *.tmp* >/dev/null 2>&1; then bad="$bad left a temporary file;"; fi
  if [ -n "$bad" ]; then
    echo "FAIL $name:$bad stderr: $(head -c 300 stderr.txt)"
    fails=$((fails + 1))
  else
    echo "ok   $name: $(cat stderr.txt)"
    passes=$((passes + 1))
  fi
}

outs="--out out.png --depth-out out.pfm --stats out.json"
expect_error "truncated raw"        short.raw $ok $outs
expect_error "raw one byte long"    long.raw $ok $outs
expect_error "wrong dims"           vol.raw --dims 24 24 25 --type uint8 --iso 100 $outs
expect_error "wrong type size"      vol.raw --dims 24 24 24 --type int16 --iso 100 $outs
expect_error "unknown type"         vol.raw --dims 24 24 24 --type int128 --iso 100 $outs
expect_error "zero dim"             vol.raw --dims 0 24 24 --type uint8 --iso 100 $outs
expect_error "dim too large"        vol.raw --dims 65537 1 1 --type uint8 --iso 100 $outs
expect_error "huge declared size"   vol.raw --dims 65536 65536 65536 --type float32 --iso 100 $outs
expect_error "truncated gzip"       cut.raw.gz $ok $outs
# 16 GiB declared by a 23-byte file: must fail at once, without allocating
# the 16 GiB (the buffer grows with the data; ulimit makes sure, except in
# sanitizer builds, whose shadow memory needs the address space).
if ( fails=0; [ -n "${ISC_SANITIZED:-}" ] || ulimit -v 4000000
     expect_error "tiny gzip, 16 GiB declared" tiny.raw.gz --dims 2048 2048 1024 --type float32 --iso 1 $outs
     [ "$fails" -eq 0 ] ); then passes=$((passes + 1)); else fails=$((fails + 1)); fi
expect_error "gzip bad crc"         crc.raw.gz $ok $outs
expect_error "garbage gzip header"  garbage.raw.gz $ok $outs
expect_error "raw data named .gz"   notgz.raw.gz $ok $outs
expect_error "garbage after gzip"   trail.raw.gz $ok $outs
expect_error "zeros, then garbage"  zerotrail.raw.gz $ok $outs
expect_error "gzip member too many" extra.raw.gz $ok $outs
expect_error "missing file"         nothere.raw $ok $outs
expect_error "directory as volume"  adir $ok $outs
expect_error "non-finite iso"       vol.raw --dims 24 24 24 --type uint8 --iso nan $outs
expect_error "unwritable image"     vol.raw $ok --out /nonexistent/dir/out.png --depth-out out.pfm
expect_error "image under a file"   vol.raw $ok --out vol.raw/out.png --stats out.json
expect_error "unwritable depth"     vol.raw $ok --out out.png --depth-out /nonexistent/out.pfm
expect_error "unwritable stats"     vol.raw $ok --out out.png --stats /nonexistent/out.json
expect_error "image is a directory" vol.raw $ok --out adir --depth-out out.pfm

# The v0.3 flags: hostile host depth files and bad values fail before any
# output is written.
for f in cut long huge wrap size colour garbage scale negative; do
  expect_error "host depth $f"      vol.raw $ok --host-depth depth_$f.pfm $outs
done
expect_error "host depth missing"   vol.raw $ok --host-depth nothere.pfm $outs
expect_error "host depth directory" vol.raw $ok --host-depth adir $outs
expect_error "17 isosurfaces"       vol.raw $ok $(for i in $(seq 1 16); do echo --iso $((100 + i)); done) $outs
expect_error "iso colour too large" vol.raw $ok --iso 50:1,1,1.5 $outs
expect_error "iso value twice"      vol.raw $ok --iso 100:1,0,0,1 $outs
expect_error "clip plane zero"      vol.raw $ok --clip-plane 0,0,0,5 $outs
expect_error "clip plane overflow"  vol.raw $ok --clip-plane 1e999,0,0,0 $outs
expect_error "clip box inverted"    vol.raw $ok --clip-box 9,0,0,1,9,9 $outs
expect_error "cap width negative"   vol.raw $ok --cap-window 10,-1 $outs
expect_error "opacity threshold"    vol.raw $ok --opacity-threshold 2 $outs
expect_error "pick outside"         vol.raw $ok --pick 16,0 $outs
expect_error "pick huge"            vol.raw $ok --pick 99999999999999999999,0 $outs

# And the good input works, writing all three outputs.
rm -f out.png out.pfm out.json
if "$isocast" render vol.raw.gz $ok $outs >/dev/null 2>stderr.txt && [ -s out.png ] && [ -s out.pfm ] && [ -s out.json ]; then
  echo "ok   good input renders all outputs"
  passes=$((passes + 1))
else
  echo "FAIL good input: $(cat stderr.txt)"
  fails=$((fails + 1))
fi
# Two gzip members, or zero padding after the data, read as the one member.
for f in members padded; do
  rm -f out.png
  if "$isocast" render $f.raw.gz $ok --out out.png >/dev/null 2>stderr.txt &&
     "$isocast" render vol.raw.gz $ok --out ref.png >/dev/null 2>>stderr.txt && cmp -s out.png ref.png; then
    echo "ok   $f.raw.gz renders as vol.raw.gz"
    passes=$((passes + 1))
  else
    echo "FAIL $f.raw.gz: $(cat stderr.txt)"
    fails=$((fails + 1))
  fi
done
# The flags' good values render (a host depth and caps need no library
# feature beyond the header's).
rm -f out.png out.pfm out.json
if "$isocast" render vol.raw.gz $ok --iso 50:1,0,0,0.3 --clip-plane 1,0,0,-11 --cap-window 100,50 \
     --opacity-threshold 0.9 --host-depth depth_ok.pfm $outs >/dev/null 2>stderr.txt &&
   [ -s out.png ] && [ -s out.pfm ] && [ -s out.json ]; then
  echo "ok   good v0.3 flags render all outputs"
  passes=$((passes + 1))
else
  echo "FAIL good v0.3 flags: $(cat stderr.txt)"
  fails=$((fails + 1))
fi
# Found by a review of the CLI (docs/reliability.md): one test each.
check() {  # name, then a shell condition
  local name=$1
  shift
  if eval "$@"; then
    echo "ok   $name"
    passes=$((passes + 1))
  else
    echo "FAIL $name: $(head -c 300 stderr.txt 2>/dev/null)"
    fails=$((fails + 1))
  fi
}
# Two outputs naming one file, spelt differently.
expect_error "outputs ./out.png and out.png" vol.raw $ok --out out.png --stats ./out.png
expect_error "outputs dir/../out.png and out.png" vol.raw $ok --out out.png --depth-out adir/../out.png
# A stats file that cannot be written leaves the image uncommitted.
rm -f out.png
"$isocast" render vol.raw $ok --out out.png --stats /dev/full >/dev/null 2>stderr.txt; rc=$?
check "stats on a full disk: status 2, no image" '[ $rc -eq 2 ] && [ ! -e out.png ]'
# Output lost on stdout fails the command.
"$isocast" render vol.raw $ok --pick 8,8 >/dev/full 2>stderr.txt; rc=$?
check "pick to a full stdout: status 2" '[ $rc -eq 2 ] && grep -q "standard output" stderr.txt'
# A file name of 240 bytes (the temporary's name must stay within NAME_MAX).
long=$(printf 'x%.0s' $(seq 1 240)).png
"$isocast" render vol.raw $ok -q --out "$long" >/dev/null 2>stderr.txt; rc=$?
check "a 244-byte output name" '[ $rc -eq 0 ] && [ -s "$long" ]'
rm -f "$long"
# JSON is UTF-8 whatever the file name's bytes.
cp vol.raw "$(printf 'v\xff.raw')"
"$isocast" render "$(printf 'v\xff.raw')" $ok -q --stats out.json >/dev/null 2>stderr.txt; rc=$?
check "stats of a non-UTF-8 file name parse" 'python3 -c "import json,sys; json.load(open(\"out.json\", encoding=\"utf-8\"))" 2>>stderr.txt'
# The library's own bounds are accepted (compared in float, as it does).
"$isocast" render vol.raw $ok -q --clip-plane 1,0,0,-11 --cap-window 1e30,1e30 --out out.png >/dev/null 2>stderr.txt; rc=$?
check "--cap-window at its bounds" '[ $rc -eq 0 ]'
# Camera vectors whose squares overflow.
"$isocast" render vol.raw $ok -q --eye 1e200,1e200,1e200 --out out.png >/dev/null 2>stderr.txt; rc=$?
check "--eye 1e200,1e200,1e200 is not the centre" '! grep -q "equals" stderr.txt'
"$isocast" render vol.raw $ok -q --eye 11.5,11.5,100 --up 1e300,1e300,0 --out out.png >/dev/null 2>stderr.txt; rc=$?
check "--up 1e300,1e300,0 is not parallel" '[ $rc -eq 0 ]'
# Control bytes of an output name are shown escaped (an ESC would drive
# the terminal).
"$isocast" render vol.raw $ok -q --out "$(printf 'no\033[31mdir/out.png')" >/dev/null 2>stderr.txt; rc=$?
check "an output name's ESC is escaped" '[ $rc -eq 2 ] && ! grep -q "$(printf "\033")" stderr.txt && grep -qF "no\\x1b[31mdir" stderr.txt'
# A study into "" or into a file is refused before it runs.
"$isocast" study --quick --accuracy-only --scenes ml64 --size 16x16 --frames 1 --no-charts --out '' >/dev/null 2>stderr.txt; rc=$?
check "study --out ''" '[ $rc -eq 2 ] && [ ! -e /study.csv ]'
"$isocast" study --quick --accuracy-only --scenes ml64 --size 16x16 --frames 1 --no-charts --out vol.raw >/dev/null 2>stderr.txt; rc=$?
check "study --out a file" '[ $rc -eq 2 ] && grep -q "not a directory" stderr.txt'
echo "cli errors: $passes passed, $fails failed"
[ "$fails" -eq 0 ]
