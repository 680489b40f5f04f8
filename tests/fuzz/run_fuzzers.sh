#!/usr/bin/env bash
# Runs every libFuzzer target of BUILD_DIR for SECONDS each, seeded with the fixtures, the
# malformed corpus, google/draco's files and the committed regressions. Fails on any crash,
# out-of-memory or timeout; the failing input is left in the target's artifacts folder and
# must be committed to tests/fuzz/regressions/TARGET/ once fixed.
# No -rss_limit_mb: libFuzzer watches RSS from a second thread, and a sanitized build forks its
# Draco decoder worker only while single-threaded (GCC 12's sanitizer allocator is not
# fork-safe), so with that thread Draco would decode in process, outside its memory bound.
# -malloc_limit_mb still refuses any single allocation over 1 GiB; the worker has its watchdog.
set -euo pipefail
build=$1
seconds=${2:-60}
here=$(cd "$(dirname "$0")" && pwd)
shared="$here/../../../shared/data/draco"
status=0
for t in fuzz_gltf fuzz_draco fuzz_gltf_draco fuzz_text_formats fuzz_frames fuzz_journal fuzz_usb_stream; do
  corpus=$(mktemp -d)
  artifacts="$build/fuzz-artifacts/$t"
  mkdir -p "$artifacts"
  cp "$here"/../fixtures/*.glb "$here"/../fixtures/*.gltf "$corpus"/ 2>/dev/null || true
  find "$here/../malformed" -type f ! -name '*.py' ! -name '*.tsv' -exec cp {} "$corpus"/ \;
  find "$here/regressions/$t" -type f ! -name '.keep' -exec cp {} "$corpus"/ \;
  [ -d "$shared" ] && find "$shared" -name '*.drc' -size -64k -exec cp {} "$corpus"/ \;
  echo "-- $t (${seconds}s)"
  if ! ASAN_OPTIONS=allocator_may_return_null=1:detect_leaks=1 "$build/tests/fuzz/$t" "$corpus" \
      -rss_limit_mb=0 -malloc_limit_mb=1024 -timeout=5 -max_total_time="$seconds" \
      -artifact_prefix="$artifacts/" -print_final_stats=1 > "$artifacts/log.txt" 2>&1; then
    echo "FAILED: $t — see $artifacts/log.txt"; tail -40 "$artifacts/log.txt"; status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$artifacts/log.txt" | sed "s/^/   /"
  rm -rf "$corpus"
done
exit $status
