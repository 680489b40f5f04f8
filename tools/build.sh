#!/usr/bin/env bash
# The two README commands: `tools/build.sh demo` and `tools/build.sh test`.
#   demo  — set up, build, run the main job (turnstyle demo)
#   test  — set up; release build with warnings as errors and every test (CTest, the demo report in
#           Chromium among them); the same suites under AddressSanitizer + UndefinedBehaviorSanitizer
#           (clang, with libFuzzer's coverage instrumentation, so the same tree also builds the fuzz
#           targets); the threaded session loop and bridge under ThreadSanitizer; the install +
#           find_package consumer check; an aarch64 cross-build of the core with its quick suites
#           under qemu-user; and bounded libFuzzer runs (FUZZ_SECONDS each, 60 by default; 0 skips
#           them) on both cores.
# Every stage has a time budget (seconds, for a 2-core machine; the sum is CI's 45-minute target):
# a stage over its budget says so, and the table of stage times closes the run.
# --help: this header.
case "${1:-}" in -h|--help) sed -n '2,/^# --help: this header/{/^# --help: this header/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;; esac
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-test}
jobs=$(nproc 2>/dev/null || echo 2)

stage_names=() stage_seconds=() stage_budgets=()
current="" current_start=0 current_budget=0
end_stage() {
  [ -n "$current" ] || return 0
  local took=$((SECONDS - current_start))
  stage_names+=("$current") stage_seconds+=("$took") stage_budgets+=("$current_budget")
  if [ "$took" -gt "$current_budget" ]; then
    echo "!! stage '$current' took ${took}s, over its budget of ${current_budget}s"
  fi
  current=""
}
stage() {  # stage NAME BUDGET_SECONDS
  end_stage
  current=$1 current_budget=$2 current_start=$SECONDS
  echo "== $1 (at ${SECONDS}s, budget ${2}s)"
}
stage_table() {
  local status=$?
  end_stage
  echo "== stage times (s)"
  local i total_budget=0
  for i in "${!stage_names[@]}"; do
    printf '   %-52s %5s  budget %5s%s\n' "${stage_names[$i]}" "${stage_seconds[$i]}" "${stage_budgets[$i]}" \
      "$([ "${stage_seconds[$i]}" -gt "${stage_budgets[$i]}" ] && echo '  OVER' || true)"
    total_budget=$((total_budget + stage_budgets[i]))
  done
  printf '   %-52s %5s  budget %5s\n' "total" "$SECONDS" "$total_budget"
  return $status
}
trap stage_table EXIT

# Ninja when present (tools/bootstrap.sh installs it) and the folder is not a Makefile tree.
generator_for() {  # generator_for DIR -> cmake -G arguments
  if command -v ninja >/dev/null && ! grep -qs "CMAKE_GENERATOR:INTERNAL=Unix Makefiles" "$1/CMakeCache.txt"; then
    echo "-G Ninja"
  fi
}
# A compiler cache when one is installed (none is by the bootstrap; CI measures cold builds).
launcher=()
if command -v ccache >/dev/null && [ "${TURNSTYLE_CCACHE:-1}" != 0 ]; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
configure_project() {  # configure_project SOURCE_DIR BUILD_DIR [cmake args...]
  local src=$1 dir=$2; shift 2
  # shellcheck disable=SC2046
  cmake -S "$src" -B "$dir" $(generator_for "$dir") "${launcher[@]}" "$@" >/dev/null
}
configure() { configure_project . "$@"; }  # configure BUILD_DIR [cmake args...]: this project
build() {  # build DIR [targets...]
  local dir=$1; shift
  if [ $# -gt 0 ]; then cmake --build "$dir" -j "$jobs" --target "$@"; else cmake --build "$dir" -j "$jobs"; fi
}

# Sanitizer trees: clang (about half g++'s compile time on our Eigen-heavy units under the
# sanitizers), line tables only, -O2 (docs/benchmarks.md: -O1 with coverage on everything built
# no faster and ran the suites 2.5× slower).
sanitizer_flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
                 -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DTURNSTYLE_BUILD_BENCH=OFF)

case "$mode" in
  demo)
    stage "bootstrap" 600
    tools/bootstrap.sh
    stage "release build" 1200
    configure build -DCMAKE_BUILD_TYPE=Release
    build build turnstyle_cli  # what the demo runs; `test` builds the rest in the same tree
    stage "turnstyle demo" 600
    ./build/tools/turnstyle demo
    ;;
  test)
    stage "bootstrap" 180
    tools/bootstrap.sh

    stage "release build (g++, warnings as errors)" 570
    configure build -DCMAKE_BUILD_TYPE=Release -DTURNSTYLE_WARNINGS_AS_ERRORS=ON
    build build
    stage "release tests (CTest, demo and experiment reports in Chromium)" 320
    (cd build && ctest --output-on-failure --timeout 1200 -j "$jobs")

    stage "address + undefined sanitizers: build (clang)" 590
    CC=clang CXX=clang++ configure build-asan "${sanitizer_flags[@]}" -DTURNSTYLE_SANITIZE=address,undefined \
      -DTURNSTYLE_BUILD_FUZZERS=ON -DTURNSTYLE_WARNINGS_AS_ERRORS=ON
    build build-asan
    stage "address + undefined sanitizers: tests" 380
    # The demo itself runs in the Release build above; under the sanitizers its stages are
    # covered by the unit and CLI suites (a quick demo takes over 15 minutes there on 2 cores).
    (cd build-asan && ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure --timeout 1200 -j "$jobs" -E "^(cli_demo|demo_report_in_chromium|cli_experiment_teeth_report|experiment_teeth_report_in_chromium)$")

    seconds=${FUZZ_SECONDS:-60}
    if [ "$seconds" -gt 0 ]; then
      stage "libFuzzer, ${seconds}s per target, $jobs at a time" 250
      tests/fuzz/run_fuzzers.sh build-asan "$seconds"
    fi

    stage "thread sanitizer: the worker pool, the session loop and the bridge" 190
    CC=clang CXX=clang++ configure build-tsan "${sanitizer_flags[@]}" -DTURNSTYLE_SANITIZE=thread -DTURNSTYLE_BUILD_TOOLS=OFF
    build build-tsan test_parallel test_session test_protocol test_groups
    ./build-tsan/tests/test_parallel
    ./build-tsan/tests/test_session
    ./build-tsan/tests/test_protocol
    ./build-tsan/tests/test_groups

    stage "install + find_package consumer" 10
    rm -rf build/stage build-consumer
    cmake --install build --prefix build/stage >/dev/null
    configure_project tests/consumer build-consumer -DCMAKE_PREFIX_PATH="$PWD/build/stage"
    cmake --build build-consumer -j "$jobs"
    ./build-consumer/consumer
    # The C example against the installed library, on the recording the release tests made.
    (cd build/tests/c_api && "$OLDPWD"/build-consumer/replay_c session.journal | tail -1)
    # The Python package as installed, imported from the stage with the interpreter CMake
    # prefers (the system one; CMakeLists.txt).
    if [ -d build/adapters/python/turnstyle ]; then
      python=/usr/bin/python3
      [ -x "$python" ] || python=python3
      PYTHONPATH=$(echo "$PWD"/build/stage/lib/python3*/dist-packages) "$python" -c \
        "import turnstyle; V, F = turnstyle.synthetic.icosphere(3); print('installed python module', turnstyle.__version__, 'λ₁ =', round(float(turnstyle.laplace_eigenpairs(V, F, 2)[0][1]), 3))"
    fi

    stage "aarch64 cross-build of the core, quick suites under qemu-user" 210
    # The quick suites (emulation is ~20× slower; the heavy numerics run natively above); only
    # the core library and those suites are built.
    quick=(checksum mesh validate repair normalize synthetic curves outline slippage)
    configure build-aarch64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake -DCMAKE_BUILD_TYPE=Release \
      -DTURNSTYLE_BUILD_IO=OFF -DTURNSTYLE_BUILD_BRIDGE=OFF -DTURNSTYLE_WARNINGS_AS_ERRORS=ON
    build build-aarch64 turnstyle "${quick[@]/#/test_}"
    (cd build-aarch64 && ctest --output-on-failure --timeout 1200 -j "$jobs" -R "^test_($(IFS='|'; echo "${quick[*]}")):")
    end_stage
    echo "== all passed"
    ;;
  *)
    echo "usage: tools/build.sh demo|test" >&2
    exit 2
    ;;
esac
