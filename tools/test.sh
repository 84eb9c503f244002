#!/usr/bin/env bash
# README's test command and what CI runs (.ci/run): install the Debian packages, build the release preset and run
# the whole ctest suite, then build the asan preset (AddressSanitizer + UBSan) and run the fast tests under it.
#   tools/test.sh            both
#   tools/test.sh --release  only the release build and suite
#   tools/test.sh --asan     only the sanitizer build and its fast tests
# docs/testing.md ("Sanitizers") says which tests run under ASan/UBSan and why, and what it costs.
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
case "$what" in all|--release|--asan) ;; *) echo "usage: tools/test.sh [--release|--asan]" >&2; exit 2 ;; esac

bash docker/install-deps.sh
if [ "$what" != --asan ]; then
  cmake --preset release && cmake --build --preset release && ctest --preset release
fi
if [ "$what" != --release ]; then
  # The fast tests: every ctest label "asan" (see tests/CMakeLists.txt), not the evaluations or the long soak runs.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  cmake --preset asan && cmake --build --preset asan --target asan_tests && ctest --preset asan -L asan
fi
