#!/usr/bin/env bash
# README's test command and what CI runs (.ci/run): install the Debian packages, build the release preset and run
# the whole ctest suite, then build the asan preset (AddressSanitizer + UBSan) and run CI's part of the tests under
# it (asan_tests / label asan_ci: every fuzz corpus replay, the store's tests on SQLite and PostgreSQL, and the
# server and cell units that need neither the engine nor the gRPC services: server_asan_tests, cell_asan_tests).
#   tools/test.sh             that (CI)
#   tools/test.sh --no-asan   the release suite only
#   tools/test.sh --asan-all  the release suite, then every server, cell, end-to-end and fuzz test under the asan
#                             preset (asan_all_tests / label asan; by hand: too long for CI on 2 cores)
#   tools/test.sh --asan      the same as no argument (kept for scripts from when the sanitizer run was opt-in)
# Why that split, and what each costs on 2 cores: docs/testing.md, "Sanitizers".
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in ""|--asan) target=asan_tests label=asan_ci ;; --asan-all) target=asan_all_tests label=asan ;;
  --no-asan) target="" ;; *) echo "usage: tools/test.sh [--no-asan | --asan-all]" >&2; exit 2 ;; esac

bash docker/install-deps.sh
cmake --preset release && cmake --build --preset release && ctest --preset release
if [ -n "$target" ]; then
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  cmake --preset asan && cmake --build --preset asan --target "$target" && ctest --preset asan -L "$label"
fi
