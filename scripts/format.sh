#!/usr/bin/env bash
# clang-format (the repository's .clang-format) over every C++ file git knows about (tracked,
# or untracked and not ignored).
#   scripts/format.sh           rewrites the files in place
#   scripts/format.sh --check   changes nothing; lists the files that are not formatted and
#                               exits 1 if there is any (CI)
# Formatting differs between clang-format versions; CI and this script use Debian's
# clang-format package (installed when missing).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
check=0
case "${1:-}" in
  "") ;;
  --check) check=1 ;;
  *) echo "usage: scripts/format.sh [--check]" >&2; exit 2 ;;
esac
command -v clang-format >/dev/null || bash "$root/scripts/deps.sh" clang-format
cd "$root"
files=()
while IFS= read -r -d '' f; do
  [ -f "$f" ] && files+=("$f")  # skips files deleted in the work tree but still in the index
done < <(git ls-files -z --cached --others --exclude-standard -- \
  '*.cpp' '*.hpp' '*.h' '*.cc' '*.cxx' '*.hh')
if ((check == 0)); then
  ((${#files[@]} == 0)) || clang-format -i --style=file "${files[@]}"
  exit 0
fi
bad=0
for f in "${files[@]}"; do
  if ! clang-format --style=file "$f" | cmp -s - "$f"; then
    echo "$f"
    bad=$((bad + 1))
  fi
done
if ((bad)); then
  echo "format: $bad of ${#files[@]} C++ files are not clang-format clean" \
    "($(clang-format --version)); run scripts/format.sh" >&2
  exit 1
fi
echo "format: all ${#files[@]} C++ files are clang-format clean"
