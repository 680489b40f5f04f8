#!/usr/bin/env bash
# The two README commands: `tools/build.sh demo` and `tools/build.sh test`.
#   demo  — set up, build, run the main job (turnstyle demo)
#   test  — set up, build with warnings as errors, run every test (CTest), then the same
#           tests again under AddressSanitizer + UndefinedBehaviorSanitizer, the threaded
#           session loop under ThreadSanitizer, the install +
#           find_package consumer check, an aarch64 cross-build of the core with its quick
#           suites under qemu-user, and bounded libFuzzer runs (FUZZ_SECONDS each, 60 by
#           default; 0 skips them).
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-test}
jobs=$(nproc 2>/dev/null || echo 2)
stage() { echo "== $* (at ${SECONDS}s)"; }  # stage headers carry the elapsed time
stage "bootstrap"
tools/bootstrap.sh

build() {  # build DIR [cmake args...]
  local dir=$1; shift
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$dir" -j "$jobs"
}

case "$mode" in
  demo)
    build build
    ./build/tools/turnstyle demo
    ;;
  test)
    stage "release build"
    build build -DTURNSTYLE_WARNINGS_AS_ERRORS=ON
    stage "release tests"
    (cd build && ctest --output-on-failure --timeout 1200 -j "$jobs")

    stage "sanitizers (address, undefined)"
    # Line tables only (-g1): sanitizer reports keep file:line, the build is ~17 % shorter
    # (spectral.cpp: 129 s with -g, 107 s with -g1); same -O2, so the same warnings.
    build build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
      -DTURNSTYLE_SANITIZE=address,undefined -DTURNSTYLE_WARNINGS_AS_ERRORS=ON
    # The demo itself runs in the Release build above; under the sanitizers its stages are
    # covered by the unit and CLI suites (a quick demo takes over 15 minutes there on 2 cores).
    (cd build-asan && ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure --timeout 1200 -j "$jobs" -E "^(cli_demo|demo_report_in_chromium)$")

    stage "thread sanitizer: the session loop and the bridge tests"
    cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTURNSTYLE_SANITIZE=thread -DTURNSTYLE_BUILD_TOOLS=OFF >/dev/null
    cmake --build build-tsan -j "$jobs" --target test_session test_protocol
    ./build-tsan/tests/test_session
    ./build-tsan/tests/test_protocol

    stage "install + find_package consumer"
    rm -rf build/stage build-consumer
    cmake --install build --prefix build/stage >/dev/null
    cmake -S tests/consumer -B build-consumer -DCMAKE_PREFIX_PATH="$PWD/build/stage" >/dev/null
    cmake --build build-consumer -j "$jobs"
    ./build-consumer/consumer
    # The C example against the installed library, on the recording the release tests made.
    (cd build/tests/c_api && "$OLDPWD"/build-consumer/replay_c session.journal | tail -1)

    stage "aarch64 cross-build of the core, tests under qemu-user"
    cmake -S . -B build-aarch64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake -DCMAKE_BUILD_TYPE=Release \
      -DTURNSTYLE_BUILD_IO=OFF -DTURNSTYLE_BUILD_BRIDGE=OFF -DTURNSTYLE_WARNINGS_AS_ERRORS=ON >/dev/null
    cmake --build build-aarch64 -j "$jobs"
    # The quick suites (emulation is ~20× slower; the heavy numerics run natively above).
    (cd build-aarch64 && ctest --output-on-failure --timeout 1200 -j "$jobs" -R "^test_(checksum|mesh|validate|repair|normalize|synthetic|curves|outline|slippage):")

    seconds=${FUZZ_SECONDS:-60}
    if [ "$seconds" -gt 0 ]; then
      stage "libFuzzer, ${seconds}s per target"
      CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTURNSTYLE_BUILD_FUZZERS=ON \
        -DTURNSTYLE_SANITIZE=address,undefined -DTURNSTYLE_BUILD_TOOLS=OFF >/dev/null
      cmake --build build-fuzz -j "$jobs" --target fuzz_gltf fuzz_draco fuzz_gltf_draco fuzz_text_formats fuzz_frames fuzz_journal fuzz_usb_stream
      tests/fuzz/run_fuzzers.sh build-fuzz "$seconds"
    fi
    stage "all passed"
    ;;
  *)
    echo "usage: tools/build.sh demo|test" >&2
    exit 2
    ;;
esac
