#!/usr/bin/env bash
# The library's layers (cmake/layers.txt) are linked one way only: fails (exit 1),
# listing FILE:LINE, when a header or source of include/contrail/ or src/
#
#  1. includes a header of a higher layer (core < synthesis < studies < app), or a header
#     of contrail that is in no layer;
#  2. is in no layer itself (every folder and top-level file must be listed);
#  3. below the app layer, includes yaml-cpp, nlohmann-json or muParser (the
#     app layer's private dependencies; muParser, once one, is now the tests'
#     alone), <filesystem> or <fstream> (only the app layer does file I/O); in
#     core, also DSDP.
#  4. is an installed header (include/contrail/) and includes yaml-cpp,
#     nlohmann-json or muParser: they are private to the app layer, so the
#     public API (e.g. io/config.hpp, io/registry.hpp) never exposes them.
#
# Usage: check_layers.sh [ROOT] (default: the repository holding this script).
# Needs bash, find, grep and awk. Test: Layers.NoLowerLayerIncludesAHigherOne.
set -euo pipefail

root="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
cd "$root"
table="cmake/layers.txt"
[[ -f "$table" ]] || { echo "check_layers: $root/$table not found"; exit 2; }

# PATH LAYER pairs of the table (comments and blank lines dropped).
declare -A layer_of=()
while read -r path layer _; do
  case "$layer" in
    core | synthesis | studies | app) layer_of["$path"]="$layer" ;;
    *) echo "$table: '$path $layer': unknown layer (expected core, synthesis, studies or app)"; exit 2 ;;
  esac
done < <(sed -e 's/#.*//' "$table" | awk 'NF')

declare -A rank=([core]=0 [synthesis]=1 [studies]=2 [app]=3)

# layer PATH: sets $found to the layer of PATH (relative to include/contrail/ or
# src/), by the longest table entry that is PATH, PATH without its extension, or
# a folder above it; empty when none is.
declare -A memo=()
layer() {
  local p="$1" stem="${1%.*}" len=0 k
  if [[ -v memo["$p"] ]]; then
    found="${memo[$p]}"
    return
  fi
  found=""
  for k in "${!layer_of[@]}"; do
    if [[ "$p" == "$k" || "$stem" == "$k" || "$p" == "$k"/* ]] && ((${#k} > len)); then
      found="${layer_of[$k]}"
      len=${#k}
    fi
  done
  memo["$p"]="$found"
}

status=0
files=0
includes=0
complain() {
  echo "$1"
  status=1
}

while IFS= read -r -d '' file; do
  case "$file" in
    include/contrail/*) rel="${file#include/contrail/}" ;;
    src/*) rel="${file#src/}" ;;
  esac
  [[ "$rel" == CMakeLists.txt ]] && continue
  files=$((files + 1))
  layer "$rel"
  mine="$found"
  if [[ -z "$mine" ]]; then
    complain "$file: in no layer (add its folder to $table)"
    continue
  fi
  while IFS=: read -r line header; do
    includes=$((includes + 1))
    theirs=""
    case "$header" in
      contrail/*)
        layer "${header#contrail/}"
        theirs="$found"
        if [[ -z "$theirs" ]]; then
          complain "$file:$line: includes <$header>, which is in no layer ($table)"
          continue
        fi
        ;;
      *)
        # An internal header of src/ ("io/config_reader.hpp"), included from src/.
        if [[ -f "src/$header" ]]; then
          layer "$header"
          theirs="$found"
        fi
        ;;
    esac
    if [[ -n "$theirs" ]] && ((rank[$theirs] > rank[$mine])); then
      complain "$file:$line: a $mine file includes $header (layer $theirs)"
      continue
    fi
    if [[ "$mine" != app ]]; then
      case "$header" in
        yaml-cpp/* | nlohmann/* | muParser*)
          complain "$file:$line: a $mine file includes $header (an app-layer dependency)"
          continue
          ;;
      esac
    fi
    if [[ "$file" == include/* ]]; then
      case "$header" in
        yaml-cpp/* | nlohmann/* | muParser*)
          complain "$file:$line: an installed header includes $header (private to the app layer: keep it in src/)"
          ;;
      esac
    fi
    if [[ "$mine" != app ]]; then
      case "$header" in
        filesystem | fstream) complain "$file:$line: a $mine file includes <$header> (only the app layer does file I/O)" ;;
      esac
    fi
    if [[ "$mine" == core ]]; then
      case "$header" in
        dsdp* | dsdp/*) complain "$file:$line: a core file includes $header (DSDP is the synthesis layer's)" ;;
      esac
    fi
  done < <(grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"][^">]+[">]' "$file" |
    sed -E 's/^([0-9]+):[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]([^">]+)[">].*/\1:\2/')
done < <(find include/contrail src -type f \( -name '*.hpp' -o -name '*.h' -o -name '*.cpp' -o -name '*.in' \) -print0 |
  sort -z)

if ((status == 0)); then
  echo "check_layers: $files files, $includes includes: no lower layer includes a higher one"
else
  echo "check_layers: FAILED (layers: $table)"
fi
exit "$status"
