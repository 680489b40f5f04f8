#!/usr/bin/env bash
# Runs every libFuzzer target of BUILD_DIR for SECONDS each, FUZZ_JOBS targets at a time (default:
# one per core), each starting from its committed seed corpus (tests/fuzz/corpus/TARGET/, small and
# minimized), its regressions, the fixtures (google/draco's files among them) and the malformed
# corpus. Prints per target what it did: executions and their rate, coverage (edges and features)
# at the start and at the end, and the corpus size at the start and at the end. Fails on any crash,
# out-of-memory or timeout; the failing input is left in the target's artifacts folder and must be
# committed to tests/fuzz/regressions/TARGET/ once fixed.
#   --update-corpus  merge what the run found into tests/fuzz/corpus/TARGET/ (libFuzzer -merge=1
#                    keeps only inputs that add coverage), to commit so the next run starts there.
# No -rss_limit_mb: libFuzzer watches RSS from a second thread, and a sanitized build forks its
# Draco decoder worker only while single-threaded (GCC 12's sanitizer allocator is not
# fork-safe), so with that thread Draco would decode in process, outside its memory bound.
# -malloc_limit_mb still refuses any single allocation over 1 GiB; the worker has its watchdog.
set -euo pipefail
build=$1
seconds=${2:-60}
update=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
jobs=${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 2)}
targets=(fuzz_gltf fuzz_draco fuzz_gltf_draco fuzz_text_formats fuzz_blobs fuzz_frames fuzz_journal fuzz_usb_stream)

# run_target NAME: fuzzes one target into $build/fuzz-artifacts/NAME/ (log.txt, corpus/, result).
run_target() {
  local t=$1 out="$build/fuzz-artifacts/$1"
  rm -rf "$out"
  mkdir -p "$out/corpus" "$here/corpus/$t"
  # The first folder is the run's writable corpus; the others are read once as seeds.
  if ASAN_OPTIONS=allocator_may_return_null=1:detect_leaks=1 "$build/tests/fuzz/$t" "$out/corpus" \
      "$here/corpus/$t" "$here/regressions/$t" "$here/../fixtures" "$here/../malformed" \
      -rss_limit_mb=0 -malloc_limit_mb=1024 -timeout=5 -max_total_time="$seconds" \
      -artifact_prefix="$out/" -print_final_stats=1 > "$out/log.txt" 2>&1; then
    echo ok > "$out/result"
  else
    echo failed > "$out/result"
  fi
}

# summary NAME: one line from the target's log.
summary() {
  local t=$1 log="$build/fuzz-artifacts/$1/log.txt"
  local inited done_line execs rate seeds
  inited=$(grep -m1 -E "INITED cov:" "$log" || true)
  done_line=$(grep -E "(DONE|pulse|NEW|REDUCE) +cov:" "$log" | tail -1 || true)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  seeds=$(find "$here/corpus/$t" -type f | wc -l)
  field() { echo "$1" | sed -n "s/.* $2: \([0-9]*\).*/\1/p"; }
  printf '   %-18s %9s execs %6s/s  cov %5s -> %-5s ft %6s -> %-6s corpus %4s -> %-4s (seed corpus %s files)\n' \
    "$t" "${execs:-?}" "${rate:-?}" "$(field "$inited" cov)" "$(field "$done_line" cov)" \
    "$(field "$inited" ft)" "$(field "$done_line" ft)" "$(echo "$inited" | sed -n 's/.* corp: \([0-9]*\).*/\1/p')" \
    "$(echo "$done_line" | sed -n 's/.* corp: \([0-9]*\).*/\1/p')" "$seeds"
}

# merge_into_seeds NAME: the run's inputs of at most $max_seed bytes that add coverage to the
# committed seed corpus join it (the large inputs' coverage comes from the fixtures, seeds too).
max_seed=16384
merge_into_seeds() {
  local t=$1 small="$build/fuzz-artifacts/$1/small"
  rm -rf "$small" && mkdir -p "$small"
  find "$build/fuzz-artifacts/$t/corpus" -type f -size -$((max_seed + 1))c -exec cp {} "$small"/ \;
  "$build/tests/fuzz/$t" -merge=1 "$here/corpus/$t" "$small" > "$build/fuzz-artifacts/$t/merge.txt" 2>&1
  echo "     merged into tests/fuzz/corpus/$t: $(find "$here/corpus/$t" -type f | wc -l) files, $(du -sk "$here/corpus/$t" | cut -f1) KB"
}

echo "-- ${#targets[@]} targets, ${seconds}s each, $jobs at a time"
running=0
for t in "${targets[@]}"; do
  run_target "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then
    wait -n
    running=$((running - 1))
  fi
done
wait

status=0
for t in "${targets[@]}"; do
  summary "$t"
  if [ "$(cat "$build/fuzz-artifacts/$t/result")" != ok ]; then
    echo "FAILED: $t — see $build/fuzz-artifacts/$t/log.txt"
    tail -40 "$build/fuzz-artifacts/$t/log.txt"
    status=1
  elif [ "$update" = "--update-corpus" ]; then
    merge_into_seeds "$t"
  fi
done
exit $status
