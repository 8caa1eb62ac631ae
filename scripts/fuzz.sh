#!/usr/bin/env bash
# Fuzzes every libFuzzer target of build-asan/ (scripts/sanitize.sh builds it) for SECONDS each
# (default 600), starting from the seed corpora in tests/fuzz/corpus/. What libFuzzer learns
# goes to build-asan/fuzz-corpus/ (kept between runs); a crash is written to
# build-asan/fuzz-findings/ and fails the run. Prints executions and findings per target.
#   scripts/fuzz.sh            ten minutes per target
#   scripts/fuzz.sh 30         thirty seconds per target
#   scripts/fuzz.sh 600 obj core   only these targets (e.g. two halves on two cores)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-600}
ALL_TARGETS=(obj ply_ascii ply_binary stl_ascii stl_binary off core)
TARGETS=("${@:2}")
((${#TARGETS[@]})) || TARGETS=("${ALL_TARGETS[@]}")
[[ -x build-asan/tests/fuzz/fuzz_core ]] || { echo "build-asan/ has no fuzzers: run scripts/sanitize.sh first" >&2; exit 2; }
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p build-asan/fuzz-findings
failed=0
for target in "${TARGETS[@]}"; do
  work=build-asan/fuzz-corpus/$target
  mkdir -p "$work"
  cp -n tests/fuzz/corpus/"$target"/* "$work"/  # libFuzzer adds to its corpus: not to the repo's
  log=build-asan/fuzz-findings/$target.log
  if build-asan/tests/fuzz/fuzz_$target "$work" \
      -max_total_time="$SECONDS_PER_TARGET" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix=build-asan/fuzz-findings/"$target"- -print_final_stats=1 >"$log" 2>&1; then
    status=ok
  else
    status=FINDING
    failed=1
  fi
  runs=$(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  echo "fuzz_$target: $status, $runs executions in ${SECONDS_PER_TARGET} s, corpus $(ls "$work" | wc -l) (log: $log)"
  [[ $status == ok ]] || tail -30 "$log"
done
exit $failed
