#!/usr/bin/env bash
# README's test command and what CI runs (.ci/run): install the Debian packages, build the release preset and run
# the whole ctest suite.
#   tools/test.sh            that (CI)
#   tools/test.sh --asan     then also build the asan preset (AddressSanitizer + UBSan) and run the fast tests
#                            under it; not in CI yet: its time on 2 cores is not measured (docs/testing.md,
#                            "Sanitizers")
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in ""|--asan) ;; *) echo "usage: tools/test.sh [--asan]" >&2; exit 2 ;; esac

bash docker/install-deps.sh
cmake --preset release && cmake --build --preset release && ctest --preset release
if [ "${1:-}" = --asan ]; then
  # The fast tests: the server, cell and end-to-end tests and every fuzz corpus replay (asan_tests in
  # tests/CMakeLists.txt), not the engine's evaluation-sized tests and benchmarks.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  cmake --preset asan && cmake --build --preset asan --target asan_tests && ctest --preset asan -L asan
fi
