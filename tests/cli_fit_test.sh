#!/bin/sh
# cgrid fit on the paper's Fig. 4/5 set-ups (NACA 0012, 21x11 control grid,
# vertical design variables on the lower and upper faces, a target that moves
# the lower surface): the Jacobian's rank and condition are printed, a
# rank-deficient Jacobian is a warning that names the variables spanning its
# null space, and the default (truncated) answer is a usable design vector
# where the unregularized one (--rcond 0) is not.
set -u
cgrid="$1"; src=$(cd "$2" && pwd); data=$(cd "$3" && pwd)
work=$(mktemp -d /tmp/cgrid-cli-fit-XXXXXX)
export CGRID_DEVICE=ref
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
run() { # run RC DESCRIPTION NEEDLE -- command...: stdout in $work/out, stderr in $work/err
  want="$1"; what="$2"; needle="$3"; shift 4
  "$@" >"$work/out" 2>"$work/err"; rc=$?
  if [ "$rc" != "$want" ]; then fail "$what: exit $rc, expected $want"; cat "$work/err"; return; fi
  if [ -n "$needle" ] && ! grep -qF -- "$needle" "$work/out" "$work/err"; then
    fail "$what: output lacks '$needle'"; cat "$work/out" "$work/err"
  fi
}
# case NAME STATIONS HELD: a 21x11 box, STATIONS per design face; HELD=1 holds
# the upper surface (points 0..100) by internal boundary conditions (Fig. 5),
# 0 leaves it in the cost function (Fig. 4)
mkcase() {
  cat >"$work/$1.yaml" <<EOF
geometries:
  - {name: airfoil, naca: "0012", points: 201}
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      imin: fixed
      imax: fixed
      jmin: {type: design, even: $2, direction: [0, 1]}
      jmax: {type: design, even: $2, direction: [0, 1]}
EOF
  [ "$3" = 1 ] && printf 'fixed_points:\n  - {geometry: airfoil, range: [0, 100]}\n' >>"$work/$1.yaml"
}
mkcase fig5 8 1
mkcase fig4 16 0
mkcase rank 23 0
# the original points, and a target: the lower surface (points 101..199) moved
# by six sine modes in x and a deterministic ripple no smooth field fits
awk 'BEGIN { for (i = 0; i < 16; i++) print 0 }' >"$work/zero.dv"
"$cgrid" deform "$work/fig5.yaml" --dv "$work/zero.dv" -o "$work/orig" >/dev/null 2>&1 ||
  fail "deform to get the original airfoil"
awk 'BEGIN { pi = atan2(0, -1); split("0.0011 -0.0007 0.0005 -0.0003 0.0002 -0.0001", a, " ") }
     NR == 1 { print; next }
     { p = NR - 2; y = $2
       if (p >= 101 && p < 200) { y += 0.0001 * sin(1000 * p); for (k = 1; k <= 6; k++) y += a[k] * sin(k * pi * $1) }
       printf "%.17g %.17g\n", $1, y }' "$work/orig/airfoil.dat" >"$work/target.dat"
# the target displacement scale: max over points of |target - original|
scale=$(awk 'NR == FNR { if (FNR > 1) { x[FNR] = $1; y[FNR] = $2 }; next }
             FNR > 1 { d = sqrt(($1 - x[FNR])^2 + ($2 - y[FNR])^2); if (d > m) m = d }
             END { printf "%.6e", m }' "$work/orig/airfoil.dat" "$work/target.dat")
maxd() { awk '!/^#/ { v = $2 < 0 ? -$2 : $2; if (v > m) m = v } END { printf "%.17g", m }' "$1"; }
rms_after() { sed -n 's/.*RMS distance [^ ]* -> \([^;]*\);.*/\1/p' "$work/out"; }
# holds A OP K B: is A OP K*B, in numbers
holds() { awk -v a="$1" -v k="$3" -v b="$4" "BEGIN { exit !(a $2 k * b) }"; }

run 0 "fit --help" "--rcond R: drop singular values <= R sigma_max" -- "$cgrid" fit --help
grep -qF "default 0.001" "$work/out" || fail "fit --help does not state the default cut-off"

# pair CASE NEEDLE: the default fit and --rcond 0 of CASE to the target, each
# printing NEEDLE and the condition numbers; their outputs in
# $work/CASE{,u}.{out,err}, RMS after in rms and rmsu, max |D| in d and du
pair() {
  for f in "" "--rcond 0"; do
    o="$work/$1${f:+u}"
    run 0 "$1 fit $f" "$2" -- "$cgrid" fit "$work/$1.yaml" --target "airfoil=$work/target.dat" -o "$o" $f
    cat "$work/out"
    grep -q "condition [0-9.e+-]* over all, [0-9.e+-]* over the [0-9]* kept" "$work/out" ||
      fail "$1 fit $f prints no condition numbers"
    cp "$work/out" "$o.out"; cp "$work/err" "$o.err"
    eval "rms${f:+u}=\$(rms_after)"
    eval "d${f:+u}=\$(maxd \$o/fit.dv)"
  done
  echo "$1: RMS $rms (unregularized $rmsu), max|D| $d (unregularized $du), scale $scale"
  holds "$rms" "<=" 1.10 "$rmsu" || fail "$1: default RMS $rms more than 10 % above $rmsu"
}

# Fig. 5: upper surface held; the upper face reaches the airfoil only around it
pair fig5 "rank 10 of 16 (singular values > 1e-10 sigma_max"
holds "$d" "<=" 0.01 "$du" || fail "fig5: default max|D| $d not 100x below the unregularized $du"
for e in "$work/fig5.err" "$work/fig5u.err"; do
  grep -q "warning: Jacobian rank 10 < 16 design variables: 6 directions" "$e" ||
    fail "fig5: no rank warning in $e"
  n=$(sed -n 's/.*leaves none://p' "$e" | tr ',' '\n' | grep -c "box\.jmax\.")
  [ "$n" = 6 ] || fail "fig5: $n upper-face variables named for the 6 null directions in $e"
done

# Fig. 4: upper surface in the cost function
pair fig4 "rank 31 of 32"
holds "$d" "<" 100 "$scale" || fail "fig4: default max|D| $d >= 100 x target scale $scale"
holds "$du" ">" 100 "$scale" || fail "fig4: unregularized max|D| $du below 100 x $scale: shows nothing"
grep -q "max |D| $(awk -v v="$du" 'BEGIN { printf "%.4e", v }')" "$work/fig4u.out" ||
  fail "fig4: printed max |D| is not fit.dv's $du"

# 23 stations on each 21-node face: rank 32 of 46, 14 null directions named
run 0 "23+23 fit" "warning: Jacobian rank 32 < 46 design variables: 14 directions" -- \
  "$cgrid" fit "$work/rank.yaml" --target "airfoil=$work/target.dat" -o "$work/fr"
cat "$work/err"
n=$(sed -n 's/.*leaves none://p' "$work/err" | tr ',' '\n' | grep -c "box\.j")
[ "$n" = 14 ] || fail "23+23 fit: $n variables named for 14 null directions"

# bounds (NLopt) and Tikhonov report the same Jacobian
run 0 "bounded fit" "rank 10 of 16" -- \
  "$cgrid" fit "$work/fig5.yaml" --target "airfoil=$work/target.dat" -o "$work/fb" --bounds
run 0 "Tikhonov fit" "Tikhonov, no truncation" -- \
  "$cgrid" fit "$work/fig5.yaml" --target "airfoil=$work/target.dat" -o "$work/ft" --tikhonov 1e-6

# bad numbers and combinations are usage errors
run 2 "rcond 1" "--rcond expects a number in [0, 1)" -- \
  "$cgrid" fit "$work/fig5.yaml" --target "airfoil=$work/target.dat" -o "$work/fx" --rcond 1
run 2 "tikhonov word" "--tikhonov expects a number >= 0, got 'x'" -- \
  "$cgrid" fit "$work/fig5.yaml" --target "airfoil=$work/target.dat" -o "$work/fx" --tikhonov x
run 2 "rcond with bounds" "--bounds has none" -- \
  "$cgrid" fit "$work/fig5.yaml" --target "airfoil=$work/target.dat" -o "$work/fx" --bounds --rcond 0
[ -e "$work/fx" ] && fail "a refused fit left $work/fx"

rm -rf "$work"
[ "$fails" = 0 ] && echo "cli_fit_test: all checks passed"
exit "$fails"
