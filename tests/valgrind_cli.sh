#!/usr/bin/env bash
# valgrind memcheck of the CLI (issue 6): renders a small volume with every
# method this build has and every intersection mode, and fails on any
# memcheck error or any definite/indirect leak (ours; "still reachable"
# blocks of the C and OSMesa runtimes are not leaks). Also runs one failing
# invocation (a truncated file) the same way: exit status 2, no leaks.
#
#   tests/valgrind_cli.sh path/to/isocast
set -u
isocast=${1:?usage: valgrind_cli.sh ISOCAST}
isocast="$(cd "$(dirname "$isocast")" && pwd)/$(basename "$isocast")"
command -v valgrind >/dev/null || { echo "valgrind_cli: valgrind is not installed (apt-get install valgrind)"; exit 1; }
work=$(mktemp -d "${TMPDIR:-/tmp}/isc_valgrind.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
python3 -c "
n = 24
open('vol.raw', 'wb').write(bytes(max(0, min(255, int(200 - 20 * ((i - 11.5) ** 2 + (j - 11.2) ** 2 + (k - 11.7) ** 2) ** 0.5)))
          for k in range(n) for j in range(n) for i in range(n)))
open('short.raw', 'wb').write(b'\0' * 100)
"
vg=(valgrind --tool=memcheck --error-exitcode=99 --leak-check=full
    --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect
    --track-origins=yes --quiet)
args="--dims 24 24 24 --type uint8 --iso 100 --size 48x40 --threads 2"
fails=0
run() {  # expected status, then the isocast arguments
  local want=$1
  shift
  "${vg[@]}" --log-file=vg.log "$isocast" "$@" >out.txt 2>&1
  local rc=$?
  if [ "$rc" -ne "$want" ] || [ -s vg.log ]; then
    echo "FAIL (exit $rc, want $want): isocast $*"
    cat vg.log out.txt | head -40
    fails=$((fails + 1))
  else
    echo "ok   isocast $*"
  fi
}
for method in brute minmax; do
  for isect in sample linear secant:3 exact; do
    run 0 render vol.raw $args --method $method --isect $isect --out o.png --depth-out o.pfm --stats o.json
  done
done
# Issue 4's state: several surfaces, clipping with caps, picking; and the
# polygon methods over a short turntable.
multi="--dims 24 24 24 --type uint8 --iso 60 --iso 140:1,0.2,0.1,0.4 --size 48x40 --threads 2"
run 0 render vol.raw $multi --clip-plane 1,0,0,-10 --clip-box 4,4,4,14,14,14 --clip-box-outside \
  --cap-window 100,200 --isect exact --pick 24,20 --out m.png
for method in parc isbs-full; do
  run 0 render vol.raw $multi --clip-plane 0,1,0,-8 --method $method --turntable 3 --turn-step 5 \
    --out "t_${method}_%02d.png"
done
run 2 render short.raw $args --out bad.png
echo "valgrind_cli: $fails failed"
[ "$fails" -eq 0 ]
