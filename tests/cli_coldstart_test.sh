#!/bin/sh
# First runs compile only what they use: `cgrid info` builds no kernel
# program, a demo on an empty cache builds one (interpolation; its small
# table is solved on the host), `cgrid cache warm` writes an entry for every
# program, and a demo after it builds none and writes none. Counts, not
# timings. Needs an OpenCL device (77: skipped without one).
set -u
cgrid="$1"
work=$(mktemp -d /tmp/cgrid-coldstart-XXXXXX)
trap 'rm -rf "$work"' EXIT
export CGRID_DEVICE=ref # commands name the device they test
dev="${CGRID_TEST_OPENCL_DEVICE:-cpu}"
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
entries() { "$cgrid" cache list | grep -c '\.clbin$'; }
built() { grep -c 'built from source' "$1"; }

export XDG_CACHE_HOME="$work/cold"
CGRID_DEBUG=1 "$cgrid" info >/dev/null 2>"$work/info.err" || fail "cgrid info failed"
[ "$(built "$work/info.err")" = 0 ] || fail "cgrid info built a program: $(cat "$work/info.err")"

if ! CGRID_DEBUG=1 "$cgrid" demo --device "$dev" -o "$work/out" >/dev/null 2>"$work/cold.err"; then
  if grep -q "unknown device" "$work/cold.err"; then
    echo "SKIP: no OpenCL device '$dev': $(tail -1 "$work/cold.err")"; exit 77
  fi
  fail "cold demo failed: $(cat "$work/cold.err")"
fi
[ "$(built "$work/cold.err")" = 1 ] && grep -q 'kernel program interp built' "$work/cold.err" ||
  fail "cold demo: expected one program (interp) built, got: $(grep 'built from source' "$work/cold.err")"

export XDG_CACHE_HOME="$work/warm"
"$cgrid" cache warm --device "$dev" >"$work/warm.out" 2>"$work/warm.err" ||
  fail "cache warm failed: $(cat "$work/warm.err")"
np=$(sed -n 's/^cgrid cache warm: \([0-9]*\) programs.*/\1/p' "$work/warm.out")
[ -n "$np" ] && [ "$np" -gt 1 ] && [ "$(entries)" = "$np" ] ||
  fail "cache warm: '$(cat "$work/warm.out")' but $(entries) entries"
CGRID_DEBUG=1 "$cgrid" demo --device "$dev" -o "$work/out" >/dev/null 2>"$work/after.err" ||
  fail "demo after warm failed: $(cat "$work/after.err")"
[ "$(built "$work/after.err")" = 0 ] && grep -q 'kernel cache: loaded' "$work/after.err" ||
  fail "demo after warm compiled: $(grep 'built from source' "$work/after.err")"
[ "$(entries)" = "$np" ] || fail "demo after warm changed the entries: $(entries), expected $np"

"$cgrid" cache warm --device ref >"$work/ref.out" 2>&1 && grep -q "no kernels to build" "$work/ref.out" ||
  fail "cache warm on ref: $(cat "$work/ref.out")"
"$cgrid" cache warm --bogus >/dev/null 2>&1
[ $? = 2 ] || fail "cache warm --bogus: expected exit 2"

[ "$fails" = 0 ] && echo "cli_coldstart_test: all passed"
[ "$fails" = 0 ]
