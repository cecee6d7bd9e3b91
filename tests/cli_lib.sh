# Helpers of the CLI test scripts (sourced): failures counted in $fails,
# commands run with their output in $work/out and $work/err.
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
run() { # run RC DESCRIPTION -- command...: output in $work/out, $work/err
  want="$1"; what="$2"; shift 3
  "$@" >"$work/out" 2>"$work/err"; rc=$?
  [ "$rc" = "$want" ] || { fail "$what: exit $rc, expected $want"; cat "$work/out" "$work/err"; }
}
