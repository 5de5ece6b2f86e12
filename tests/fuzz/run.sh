#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded time: run.sh FUZZ_DIR TARGET SECONDS.
# New inputs go to FUZZ_DIR/corpus/TARGET (the repo's tests/fuzz/corpus/TARGET
# is only read), crashes to FUZZ_DIR/artifacts/TARGET/, the log to
# FUZZ_DIR/logs/TARGET.log. Prints one summary line; exit 0 iff no crash.
set -uo pipefail
dir=$1 t=$2 secs=$3
src=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$dir/corpus/$t" "$dir/artifacts/$t" "$dir/logs"
log=$dir/logs/$t.log
dict=()
[ -f "$src/$t.dict" ] && dict=(-dict="$src/$t.dict")
# -max_len: the largest real input of the kind, with room (robot files ~3 kB).
case $t in
  fuzz_param_file|fuzz_robot_file|fuzz_lcm_log) max_len=16384 ;;
  *) max_len=4096 ;;
esac
ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1} \
  "$dir/$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len="$max_len" \
  -artifact_prefix="$dir/artifacts/$t/" -print_final_stats=1 "${dict[@]}" \
  "$dir/corpus/$t" "$src/corpus/$t" >"$log" 2>&1
rc=$?
stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -1; }
execs=$(stat number_of_executed_units) rate=$(stat average_exec_per_sec) new=$(stat new_units_added)
corpus=$(find "$dir/corpus/$t" "$src/corpus/$t" -type f | wc -l)
if [ $rc -ne 0 ]; then
  echo "$t: FAILED (exit $rc) after ${execs:-?} execs; log $log, artifacts in $dir/artifacts/$t/"
  grep -E "ERROR|invariant failed|runtime error|SUMMARY|Test unit written" "$log" | head -20
  tail -40 "$log"
  exit 1
fi
echo "$t: ok, ${execs:-?} execs in $secs s (${rate:-?} exec/s), $new new units, corpus $corpus files"
