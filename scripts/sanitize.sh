#!/usr/bin/env bash
# Builds the whole test suite (library, CLI, tests, in-tree example) with
# AddressSanitizer + UndefinedBehaviorSanitizer (-DCONTRAIL_SANITIZE=ON, gcc,
# RelWithDebInfo) in build-asan/ (override with BUILD_DIR) and runs ctest.
# Any test failure, leak or sanitizer report fails the run: ASan aborts on the
# first error and UBSan halts on the first report (-fno-sanitize-recover).
# Optimised at -O1 with line tables only (-g1), as ASan's documentation
# suggests: stack traces keep their file and line, and the build takes half
# the time of -O2 -g (130 s -> 65 s for tests/contraction/test_synthesis.cpp).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build-asan}"
jobs="${JOBS:-$(nproc)}"
"$root/scripts/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCONTRAIL_SANITIZE=ON -DCONTRAIL_BUILD_TESTS=ON -DCONTRAIL_BUILD_BENCHMARKS=OFF \
  -DCONTRAIL_BUILD_APPS=ON -DCONTRAIL_BUILD_EXAMPLES=ON "$@"
cmake --build "$build" -j "$jobs"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
if command -v llvm-symbolizer >/dev/null; then
  export ASAN_SYMBOLIZER_PATH="$(command -v llvm-symbolizer)"
fi
# The package test (Package.FindPackageDownstream) configures a fresh
# downstream project against the installed, sanitized static library: CMake
# takes its initial flags from CXXFLAGS/LDFLAGS, so the consumer links the
# sanitizer runtimes too.
export CXXFLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer${CXXFLAGS:+ $CXXFLAGS}"
export LDFLAGS="-fsanitize=address,undefined${LDFLAGS:+ $LDFLAGS}"
ctest --test-dir "$build" --output-on-failure -j "$jobs" ${CTEST_ARGS:-}
