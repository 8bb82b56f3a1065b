#!/usr/bin/env bash
# Checks that scripts/packages.txt names every Debian package the build uses,
# so that the README's commands work on a machine that has nothing but Debian 12.
#
#   scripts/check-deps.sh [--packages FILE] [--build-dir DIR] [--keep]
#
# It configures the project (all options that pull in dependencies: tests,
# benchmarks, examples, the CLI; and, when clang is installed, the fuzz build)
# in a scratch folder, or reads an already configured DIR, and collects every
# file the configure step found:
#   - absolute paths in CMakeCache.txt (package configuration folders such as
#     SUNDIALS_DIR, find_library/find_path/find_program results, compilers);
#   - the CMake file API's code model: every target's include folders and the
#     libraries on its link line, i.e. the imported targets' locations;
#   - pkg-config: the .pc file of each module pkg_check_modules looked up;
#   - when DIR has been built with Ninja: every system header a compiled file
#     included (ninja -t deps);
#   - the programs the scripts and tests run (RUNTIME_PROGRAMS below).
# Each file is mapped to its package with dpkg -S. The check fails, naming the
# packages, when one is neither in the list nor pulled in (Depends or
# Pre-Depends, recursively, alternatives and virtual packages resolved among
# the installed packages) by one that is. Packages of priority required and
# essential ones count as present. Entries of the list that nothing found are
# reported, not failed (some are needed only at link or run time).
#
# Exit status: 0 complete, 1 a package is missing from the list, 2 usage or
# configure error.
set -euo pipefail
trap 'echo "check-deps: internal error at line $LINENO (exit $?)" >&2' ERR
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
packages="$root/scripts/packages.txt"
build_dir=""
keep=0
while [ $# -gt 0 ]; do
  case "$1" in
    --packages) packages="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    --keep) keep=1; shift ;;
    -h|--help) sed -n '2,27p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "check-deps: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -f "$packages" ] || { echo "check-deps: $packages: no such file" >&2; exit 2; }
command -v dpkg-query >/dev/null || { echo "check-deps: dpkg-query not found (a Debian system is required)" >&2; exit 2; }

# Programs run outside CMake's configure step: figures (gnuplot), the format
# check, the fuzz and sanitizer scripts.
RUNTIME_PROGRAMS=(gnuplot clang-format clang++ llvm-symbolizer ninja cmake)
# Python modules the Python package, its tests, the notebook and the benchmarks
# import, with Debian's interpreter (each module's file maps to its package).
PYTHON_MODULES=(numpy scipy pytest matplotlib nbconvert ipykernel setuptools wheel pip)

scratch="$(mktemp -d)"
cleanup() { [ "$keep" -eq 1 ] && echo "check-deps: scratch kept in $scratch" || rm -rf "$scratch"; }
trap cleanup EXIT

configure() {  # configure DIR [ENV...] -- [CMAKE ARGS...]
  local dir="$1"; shift
  local envs=()
  while [ "$1" != "--" ]; do envs+=("$1"); shift; done
  shift
  mkdir -p "$dir/.cmake/api/v1/query"
  touch "$dir/.cmake/api/v1/query/codemodel-v2"
  if ! env "${envs[@]}" cmake -S "$root" -B "$dir" -G Ninja "$@" >"$dir.log" 2>&1; then
    echo "check-deps: configure failed ($dir.log):" >&2
    tail -n 20 "$dir.log" >&2
    exit 2
  fi
}

dirs=()
if [ -n "$build_dir" ]; then
  [ -f "$build_dir/CMakeCache.txt" ] || { echo "check-deps: $build_dir: not a configured build folder" >&2; exit 2; }
  if [ ! -d "$build_dir/.cmake/api/v1/reply" ]; then  # ask for the code model, then re-run configure
    mkdir -p "$build_dir/.cmake/api/v1/query" && touch "$build_dir/.cmake/api/v1/query/codemodel-v2"
    cmake "$build_dir" >/dev/null 2>&1 || { echo "check-deps: re-configuring $build_dir failed" >&2; exit 2; }
  fi
  dirs+=("$build_dir")
else
  configure "$scratch/main" -- -DCMAKE_BUILD_TYPE=Release -DCONTRAIL_BUILD_TESTS=ON \
    -DCONTRAIL_BUILD_BENCHMARKS=ON -DCONTRAIL_BUILD_EXAMPLES=ON -DCONTRAIL_BUILD_APPS=ON
  dirs+=("$scratch/main")
  if command -v clang++ >/dev/null; then
    configure "$scratch/fuzz" CC=clang CXX=clang++ -- -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCONTRAIL_FUZZ=ON \
      -DCONTRAIL_BUILD_TESTS=OFF -DCONTRAIL_BUILD_BENCHMARKS=OFF -DCONTRAIL_BUILD_APPS=OFF -DCONTRAIL_BUILD_EXAMPLES=OFF
    dirs+=("$scratch/fuzz")
  fi
fi

# --- collect the files ------------------------------------------------------
found="$scratch/found.txt"
: >"$found"
for d in "${dirs[@]}"; do
  # CMakeCache values that are absolute paths (lists split on ';'), except
  # CMAKE_LINKER: recorded by CMake's probe but never on the link line (the
  # compiler driver links).
  grep -E '^[A-Za-z0-9_.+-]+:(FILEPATH|PATH|STRING|INTERNAL|UNINITIALIZED)=/' "$d/CMakeCache.txt" |
    grep -v '^CMAKE_LINKER:' | sed 's/^[^=]*=//' | tr ';' '\n' >>"$found" || true
  # The code model: include folders, link-line libraries, compilers.
  if [ -d "$d/.cmake/api/v1/reply" ]; then
    cat "$d"/.cmake/api/v1/reply/*.json | grep -oE '"/[^"]+"' | tr -d '"' >>"$found" || true
  fi
  # pkg-config modules looked up by pkg_check_modules.
  for mod in $(sed -n 's/^__pkg_config_arguments_[A-Za-z0-9_]*:INTERNAL=//p' "$d/CMakeCache.txt" | tr ';' '\n' |
                 grep -vE '^(REQUIRED|QUIET|IMPORTED_TARGET|GLOBAL|NO_CMAKE_PATH|NO_CMAKE_ENVIRONMENT_PATH)$' || true); do
    pkg-config --path "$mod" >>"$found" 2>/dev/null || true
  done
  # Headers the compiled files included (a built Ninja tree only).
  if [ -f "$d/.ninja_deps" ] && command -v ninja >/dev/null; then
    ninja -C "$d" -t deps 2>/dev/null | sed -n 's/^ \{4\}\(\/.*\)$/\1/p' >>"$found" || true
  fi
done
for prog in "${RUNTIME_PROGRAMS[@]}"; do
  if p="$(command -v "$prog")"; then
    echo "$p" >>"$found"
  else
    echo "check-deps: program '$prog' is not installed (scripts/install-deps.sh installs the list)" >&2
    echo "$prog" >>"$scratch/missing-programs.txt"
  fi
done
if [ -x /usr/bin/python3 ]; then
  for mod in "${PYTHON_MODULES[@]}"; do
    if p="$(/usr/bin/python3 -c "import $mod, os; print(os.path.realpath($mod.__file__))" 2>/dev/null)"; then
      echo "$p" >>"$found"
    else
      echo "check-deps: Python module '$mod' is not installed (scripts/install-deps.sh installs the list)" >&2
      echo "python3:$mod" >>"$scratch/missing-programs.txt"
    fi
  done
fi

# Keep system files (not the source tree, a build folder or /tmp), resolve links.
resolved="$scratch/resolved.txt"
sort -u "$found" | while IFS= read -r f; do
  case "$f" in "$root"/* | "$scratch"/* | /tmp/* | /proc/* | /dev/*) continue ;; esac
  [ -e "$f" ] || continue
  printf '%s\n' "$f"
  r="$(readlink -f "$f")"
  if [ "$r" != "$f" ]; then printf '%s\n' "$r"; fi
done | sort -u >"$resolved"

# --- map files to packages ---------------------------------------------------
# dpkg -S prints "pkg1, pkg2: /path" per owned path. A folder owned by more than
# one package (/usr/include, /usr/lib/x86_64-linux-gnu) says nothing: skipped.
owners="$scratch/owners.txt"
: >"$owners"
if [ -s "$resolved" ]; then
  xargs -d '\n' dpkg-query -S <"$resolved" 2>/dev/null | while IFS= read -r line; do
    path="${line#*: }"
    pkgs="${line%%: *}"
    if [ "$path" = "$line" ]; then continue; fi
    if [ -d "$path" ] && [[ "$pkgs" == *,* ]]; then continue; fi
    echo "$pkgs" | tr ',' '\n' | sed 's/^ *//; s/:.*$//' | while read -r p; do printf '%s\t%s\n' "$p" "$path"; done
  done | sort -u >"$owners" || true
fi
used="$scratch/used.txt"
cut -f1 "$owners" | sort -u >"$used"

# --- the list's closure over Depends and Pre-Depends -------------------------
db="$scratch/installed.txt"
dpkg-query -W -f='${Package}\t${db:Status-Abbrev}\t${Priority}\t${Essential}\t${Provides}\t${Pre-Depends}, ${Depends}\n' |
  awk -F'\t' '$2 ~ /^ii/' >"$db"
mapfile -t listed < <(grep -v '^\s*#' "$packages" | sed 's/#.*//; s/\s//g; /^$/d')
closure="$scratch/closure.txt"
awk -F'\t' -v roots="${listed[*]}" '
  function strip(s) { gsub(/\([^)]*\)/, "", s); gsub(/:[a-z0-9]+/, "", s); gsub(/[ \t]/, "", s); return s }
  { installed[$1] = 1; deps[$1] = $6
    if ($3 == "required" || $4 == "yes") base[$1] = 1
    n = split($5, pv, ","); for (i = 1; i <= n; i++) { v = strip(pv[i]); if (v != "") prov[v] = prov[v] " " $1 } }
  END {
    n = split(roots, q, " "); head = 1
    for (k in base) { q[++n] = k }
    while (head <= n) {
      p = q[head++]; if (p in seen) continue; seen[p] = 1
      m = split(deps[p], d, ",")
      for (i = 1; i <= m; i++) {
        a = split(d[i], alt, "|")
        for (j = 1; j <= a; j++) {
          name = strip(alt[j]); if (name == "") continue
          if (name in installed) q[++n] = name
          if (name in prov) { c = split(prov[name], pp, " "); for (l = 1; l <= c; l++) q[++n] = pp[l] }
        }
      }
    }
    for (p in seen) print p
  }' "$db" | sort -u >"$closure"

# --- verdict -------------------------------------------------------------------
missing="$(comm -23 "$used" "$closure")"
status=0
listed_sorted="$(printf '%s\n' "${listed[@]}" | sort -u)"
not_installed="$(comm -23 <(echo "$listed_sorted") <(cut -f1 "$db" | sort -u))"
if [ -n "$not_installed" ]; then
  echo "check-deps: listed but not installed (run scripts/install-deps.sh): $(echo $not_installed)" >&2
  status=1
fi
if [ -n "$missing" ]; then
  echo "check-deps: FAILED: the build uses packages that $packages neither lists nor pulls in:" >&2
  for p in $missing; do
    echo "  $p  (for $(awk -F'\t' -v p="$p" '$1 == p {print $2}' "$owners" | head -n 3 | paste -sd' ' -))" >&2
  done
  status=1
fi
if [ -s "$scratch/missing-programs.txt" ]; then status=1; fi
unused="$(comm -23 <(echo "$listed_sorted") "$used")"
if [ "$status" -eq 0 ]; then
  echo "check-deps: ok: $(wc -l <"$used") packages found by the build, all in or pulled in by the ${#listed[@]} listed"
  [ -n "$unused" ] && echo "check-deps: listed, no file of theirs found by configure (link/run-time only?): $(echo $unused)"
fi
exit "$status"
