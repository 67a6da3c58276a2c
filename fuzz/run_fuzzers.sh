#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build for a given time each, one
# after the other (one core each; the machine may be shared).
#
#   fuzz/run_fuzzers.sh BUILD_DIR SECONDS_PER_TARGET [TARGET...]
#
# FUZZ_SEED=N fixes libFuzzer's seed (the CI smoke run does, so that a
# failure there replays the same mutation sequence); unset, each run
# explores afresh.
# Each target starts from its committed seeds (fuzz/corpus/<target>/,
# copied, never written) plus what earlier runs in BUILD_DIR found
# (BUILD_DIR/fuzz-corpus/<target>/). Crashing inputs go to
# BUILD_DIR/fuzz-crashes/<target>-*; logs to BUILD_DIR/fuzz-logs/.
# Prints executions, executions per second and new corpus size per target
# and writes them to BUILD_DIR/fuzz-summary.txt. Exits 1 if any target
# failed (crash, leak, sanitizer report, failed check, timeout).
set -uo pipefail

build=${1:?usage: run_fuzzers.sh BUILD_DIR SECONDS [TARGET...]}
seconds=${2:?usage: run_fuzzers.sh BUILD_DIR SECONDS [TARGET...]}
shift 2
here=$(cd "$(dirname "$0")" && pwd)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(capi_sequence file_readers traverse_diff)

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# OSMesa's own per-context leaks only (documented in the file).
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$here/../tests/lsan.supp}"

mkdir -p "$build/fuzz-logs" "$build/fuzz-crashes"
summary="$build/fuzz-summary.txt"
printf '%-16s %8s %12s %10s %8s %s\n' target seconds executions exec/s corpus result >"$summary"
failed=0
for t in "${targets[@]}"; do
  bin="$build/bin/fuzz_$t"
  if [ ! -x "$bin" ]; then
    echo "run_fuzzers: $bin is missing (build with -DISC_BUILD_FUZZ=ON)" >&2
    exit 2
  fi
  work="$build/fuzz-corpus/$t"
  mkdir -p "$work"
  cp -n "$here/corpus/$t"/* "$work"/ 2>/dev/null || true
  extra=()
  [ -f "$here/dict/$t.dict" ] && extra+=("-dict=$here/dict/$t.dict")
  [ -n "${FUZZ_SEED:-}" ] && extra+=("-seed=$FUZZ_SEED")
  case "$t" in
    file_readers) extra+=(-max_len=65536) ;;
    *) extra+=(-max_len=2048) ;;
  esac
  log="$build/fuzz-logs/$t.log"
  echo "==== fuzz_$t for ${seconds}s (log: $log)"
  "$bin" "$work" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2560 \
    -print_final_stats=1 -artifact_prefix="$build/fuzz-crashes/$t-" "${extra[@]}" >"$log" 2>&1
  rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  units=$(ls "$work" | wc -l)
  result=ok
  if [ $rc -ne 0 ]; then
    result="FAILED (exit $rc)"
    failed=1
    grep -E 'ERROR|SUMMARY|fuzz check failed|Test unit written' "$log" | head -8 >&2
  fi
  printf '%-16s %8s %12s %10s %8s %s\n' "$t" "$seconds" "${execs:-?}" "${rate:-?}" "$units" "$result" \
    | tee -a "$summary"
done
cat "$summary"
exit $failed
