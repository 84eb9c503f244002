#!/usr/bin/env bash
# The lint target (cmake --build --preset release --target lint), also runnable by hand:
#   tools/lint.sh [BUILD_DIR]                 clang-tidy-14 (.clang-tidy) on every project .cc file of
#                                             BUILD_DIR/compile_commands.json, then clang-format-14 --dry-run
#                                             --Werror on the files in tools/clang_format_files.txt
#   tools/lint.sh BUILD_DIR --format-only     only the clang-format check
#   tools/lint.sh BUILD_DIR --tidy FILE...    clang-tidy on these files only
#   tools/lint.sh BUILD_DIR --format-report   clang-format --dry-run over every tracked .cc/.h: prints how many files
#                                             it would change (never fails; the tree is not reformatted)
# LINT_JOBS (default 2) clang-tidy processes at once. Exit 1 on any finding. See docs/testing.md, "Lint".
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
MODE=${2:-all}
JOBS=${LINT_JOBS:-2}
[ -f "$BUILD/compile_commands.json" ] || { echo "lint: no $BUILD/compile_commands.json (configure first)" >&2; exit 2; }

tidy() {
  echo "lint: clang-tidy-14 on $# files, $JOBS at a time (11-14 CPU-s a file: docs/testing.md, \"Lint\")"
  local rc=0 n start=$SECONDS
  printf '%s\n' "$@" | xargs -P "$JOBS" -n 1 clang-tidy-14 -p "$BUILD" --quiet > "$BUILD/clang-tidy.raw" 2>/dev/null \
    || rc=$?
  grep -E -A3 'error:|warning:' "$BUILD/clang-tidy.raw" > "$BUILD/clang-tidy.log" || true
  n=$(grep -c -E '(error|warning): .*\[' "$BUILD/clang-tidy.log" || true)
  if [ "$n" -ne 0 ]; then
    cat "$BUILD/clang-tidy.log"
    echo "lint: clang-tidy: $n findings (also in $BUILD/clang-tidy.log)"
    return 1
  fi
  if [ "$rc" -ne 0 ]; then  # clang-tidy failed on a file without printing a finding (crashed, killed, no such file)
    echo "lint: clang-tidy exited with status $rc without a finding; its output is in $BUILD/clang-tidy.raw"
    return 1
  fi
  echo "lint: clang-tidy: 0 findings ($((SECONDS - start)) s)"
}

project_sources() {
  # Every translation unit of the project itself: under the source tree, not generated under a build dir.
  /usr/bin/python3 -c 'import json,os,sys
root=os.getcwd()
for e in json.load(open(sys.argv[1])):
    f=os.path.realpath(os.path.join(e["directory"], e["file"]))
    rel=os.path.relpath(f, root)
    if not rel.startswith("..") and not rel.startswith("build") and rel.endswith(".cc"): print(rel)' \
    "$BUILD/compile_commands.json" | sort -u
}

format_check() {
  mapfile -t files < <(grep -v '^#' tools/clang_format_files.txt | grep .)
  echo "lint: clang-format-14 --dry-run --Werror on ${#files[@]} files (tools/clang_format_files.txt)"
  clang-format-14 --dry-run --Werror "${files[@]}"
  echo "lint: clang-format: 0 files to change"
}

case "$MODE" in
  all)
    mapfile -t sources < <(project_sources)
    status=0
    tidy "${sources[@]}" || status=1
    format_check || status=1
    exit $status ;;
  --format-only) format_check ;;
  --tidy) shift 2; tidy "$@" ;;
  --format-report)
    n=0; bad=0
    while read -r f; do n=$((n+1)); clang-format-14 --dry-run --Werror "$f" >/dev/null 2>&1 || bad=$((bad+1)); done \
      < <(git ls-files '*.cc' '*.h')
    echo "lint: clang-format would change $bad of $n tracked .cc/.h files (report only)" ;;
  *) echo "lint: unknown mode $MODE" >&2; exit 2 ;;
esac
