#!/usr/bin/env bash
# Keeps the documentation self-contained. Fails (exit 1), listing FILE:LINE, when
#
#  1. a file of the repository other than this script mentions a source outside it:
#     `shared/spec`, `shared/paper`, `controllers.md`, or a citation of the form
#     "spec N", "spec section N", "spec-N" (cite docs/method.md §N and the paper's
#     equation numbers instead);
#  2. a relative Markdown link `](path)` in a *.md file does not resolve to an existing
#     file or folder inside the repository (http(s)/mailto links and pure #anchors are
#     skipped; a #anchor after a path is ignored; links inside fenced code blocks too).
#
# "Files of the repository": git-tracked files plus untracked files that are not
# ignored (so that a new document is checked before it is committed). Runs from any
# directory; needs bash, git, grep and awk.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
self="scripts/check-docs.sh"
status=0

# --- 1. citations of sources outside the repository -------------------------------
pattern='shared/spec|shared/paper|controllers\.md|\bspecs?( sections?)?[ -]?(§ ?)?[0-9]'
hits="$(git ls-files -z --cached --others --exclude-standard |
  { grep -zv -x -F -- "$self" || true; } |
  xargs -0 grep -snHIiE -- "$pattern" || true)"
if [[ -n "$hits" ]]; then
  while IFS= read -r hit; do
    file="${hit%%:*}"
    rest="${hit#*:}"
    echo "$file:${rest%%:*}: cites a source outside the repository: ${rest#*:}"
  done <<<"$hits"
  status=1
fi

# --- 2. relative Markdown links -----------------------------------------------------
while IFS= read -r -d '' md; do
  [[ -f "$md" ]] || continue
  dir="$(dirname "$md")"
  # One "LINE<TAB>TARGET" per link outside fenced code blocks.
  while IFS=$'\t' read -r line target; do
    [[ -z "$target" ]] && continue
    target="${target#<}"
    target="${target%>}"
    target="${target%% *}"  # drop a link title: ](path "title")
    case "$target" in
      http://* | https://* | mailto:* | '#'*) continue ;;
    esac
    path="${target%%#*}"
    path="${path%%\?*}"
    [[ -z "$path" ]] && continue
    if [[ "$path" == /* ]]; then
      resolved="$root$path"
    else
      resolved="$root/$dir/$path"
    fi
    bad=""
    if [[ ! -e "$resolved" ]]; then
      bad="does not exist"
    else
      real="$(cd "$(dirname "$resolved")" && pwd -P)/$(basename "$resolved")"
      case "$real" in
        "$(pwd -P)"/*) ;;
        *) bad="points outside the repository" ;;
      esac
    fi
    if [[ -n "$bad" ]]; then
      echo "$md:$line: link target '$target' $bad"
      status=1
    fi
  done < <(awk '
    /^[[:space:]]*(```|~~~)/ { fence = !fence; next }
    fence { next }
    {
      s = $0
      while (match(s, /\]\([^)]*\)/)) {
        printf "%d\t%s\n", FNR, substr(s, RSTART + 2, RLENGTH - 3)
        s = substr(s, RSTART + RLENGTH)
      }
    }' "$md")
done < <(git ls-files -z --cached --others --exclude-standard -- '*.md')

if [[ $status -eq 0 ]]; then
  echo "check-docs: ok (no citation of sources outside the repository; every relative Markdown link resolves)"
fi
exit $status
