#!/usr/bin/env bash
# Static checks: clang-format (.clang-format) and clang-tidy (.clang-tidy) over the project's
# C++ sources (src/, tests/, bench/, tools/), zero findings allowed. Run by .ci/run.
#
#   scripts/check_static.sh                 # every project source (what CI runs)
#   scripts/check_static.sh --changed [REF] # only files changed against REF (default HEAD:
#                                           # uncommitted work); a changed header checks all
#   scripts/check_static.sh --fix-format    # rewrite the files clang-format would change
#
# Why CI checks everything rather than "changed files": CI starts from a fresh clone with no
# record of which commit last passed, so "changed" has no reliable base there; a merge can
# also break a file nobody touched (a header it includes). Checking all sources costs about
# 14 CPU-minutes, ~7 min on 2 idle cores (docs/TESTING.md), and keeps "zero findings on main"
# literally true.
#
# clang-tidy reads the compile commands of a configure-only tree (build-tidy/, a few seconds,
# never built), so the check needs neither ./test.sh's build nor a particular order in CI.
# Environment: P2CWS_TIDY_BUILD_DIR (default build-tidy), P2CWS_JOBS (default nproc).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${P2CWS_TIDY_BUILD_DIR:-$ROOT/build-tidy}
JOBS=${P2CWS_JOBS:-$(nproc)}
cd "$ROOT"

mode=all ref=HEAD
case "${1:-}" in
  --changed) mode=changed; ref=${2:-HEAD} ;;
  --fix-format) mode=fix ;;
  "") ;;
  *) echo "usage: $0 [--changed [REF] | --fix-format]" >&2; exit 2 ;;
esac

# Project sources: tracked or new-but-not-ignored C++ files under the project folders.
mapfile -t all < <(git ls-files --cached --others --exclude-standard -- \
  'src/*.cpp' 'src/*.h' 'tests/*.cpp' 'tests/*.h' 'bench/*.cpp' 'bench/*.h' 'tools/*.cpp' \
  'tools/*.h' | sort -u | while read -r f; do [ -f "$f" ] && echo "$f"; done)
files=("${all[@]}")
if [ "$mode" = changed ]; then
  mapfile -t files < <( { git diff --name-only "$ref" -- "${all[@]}";
                          git ls-files --others --exclude-standard -- "${all[@]}"; } | sort -u)
  if printf '%s\n' "${files[@]}" | grep -q '\.h$'; then files=("${all[@]}"); fi
fi
if [ "$mode" = fix ]; then
  clang-format -i "${all[@]}"
  echo "check_static: formatted ${#all[@]} files"
  exit 0
fi
if [ ${#files[@]} -eq 0 ]; then echo "check_static: no C++ file changed"; exit 0; fi

start=$(date +%s)
printf '\n\033[1m== %s\033[0m\n' "clang-format (${#files[@]} files)"
bad=()
for f in "${files[@]}"; do clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f"); done
if [ ${#bad[@]} -gt 0 ]; then
  printf 'not clang-formatted (fix: clang-format -i FILE, or %s --fix-format):\n' "$0"
  printf '  %s\n' "${bad[@]}"
fi

printf '\n\033[1m== %s\033[0m\n' "clang-tidy"
mkdir -p "$BUILD"
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DP2CWS_BUILD_TESTS=ON \
  -DP2CWS_BUILD_BENCH=ON -DP2CWS_WITH_TORCH=ON -DP2CWS_SANITIZE=OFF -DP2CWS_ONLY_TESTS= \
  -DCMAKE_EXPORT_COMPILE_COMMANDS=ON > "$BUILD/configure.log" 2>&1 ||
  { cat "$BUILD/configure.log"; echo "check_static: CMake configure failed" >&2; exit 1; }
# clang-tidy runs on translation units; headers are checked through them (HeaderFilterRegex).
mapfile -t units < <(printf '%s\n' "${files[@]}" | grep '\.cpp$' |
  while read -r f; do grep -q "\"file\": \"$ROOT/$f\"" "$BUILD/compile_commands.json" && echo "$f"; done)
log=$(mktemp)
trap 'rm -f "$log"' EXIT
tidy_rc=0
printf '%s\n' "${units[@]}" |
  xargs -r -P "$JOBS" -n 1 clang-tidy -p "$BUILD" --quiet >"$log" 2>&1 || tidy_rc=$?
findings=$(grep -cE '^/.*: (warning|error): ' "$log" || true)
if [ "$tidy_rc" -ne 0 ] || [ "$findings" -ne 0 ]; then
  grep -vE '^[0-9]+ warnings? (and [0-9]+ errors? )?generated\.$|^Suppressed|^Use -header-filter|^Error while processing' "$log" || true
fi
echo "check_static: ${#files[@]} files formatted-checked (${#bad[@]} not formatted)," \
  "${#units[@]} translation units tidied ($findings findings) in $(($(date +%s) - start)) s"
[ ${#bad[@]} -eq 0 ] && [ "$tidy_rc" -eq 0 ] && [ "$findings" -eq 0 ]
