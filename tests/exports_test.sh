#!/bin/sh
# The shared library's dynamic function symbols are exactly the functions
# public headers declare (include/cgrid.h, and include/cgrid_mpi.h in a
# build with MPI): every declaration carries CGRID_EXPORT, the rest of the
# library is built with hidden visibility.
# Args: libcgrid.so, then the public headers.
set -eu
lib=$1
shift
header="$*"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() {
  echo "FAIL: $*"
  exit 1
}

# functions (text, weak, indirect) the library defines for the dynamic linker
nm -D --defined-only "$lib" | awk 'NF == 3 && $2 ~ /^[TWi]$/ { print $3 }' |
  grep -v '^_\(init\|fini\)$' | sort -u >"$work/exported"
# declarations: a line at column 0 naming cgrid_x( that is no typedef
cat "$@" | grep -E '^[A-Za-z]' | grep -Ev '^(typedef|extern|enum|struct|union)\b' |
  grep -E '\bcgrid_[a-z0-9_]+\(' >"$work/decl_lines" || true
sed -E 's/^[^(]*\b(cgrid_[a-z0-9_]+)\(.*/\1/' "$work/decl_lines" | sort -u >"$work/declared"
[ "$(wc -l <"$work/declared")" -ge 100 ] || fail "only $(wc -l <"$work/declared") declarations found in $header"
if grep -v '^CGRID_EXPORT ' "$work/decl_lines" >"$work/unmarked"; then
  fail "declared without CGRID_EXPORT: $(cat "$work/unmarked")"
fi
extra=$(comm -23 "$work/exported" "$work/declared")
missing=$(comm -13 "$work/exported" "$work/declared")
[ -z "$extra" ] || fail "exported but not declared in $header:" $extra
[ -z "$missing" ] || fail "declared in $header but not exported by $lib:" $missing
echo "OK: $(wc -l <"$work/exported") exported functions, each declared in $header"
