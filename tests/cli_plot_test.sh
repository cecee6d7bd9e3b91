#!/bin/sh
# cgrid plot: a PNG of the requested width for a 2-D case (examples/
# naca0012.yaml) and a 3-D case (a tapered, swept wing as a Plot3D surface
# of quads in a box grid, and a point cloud in a second grid), measured by
# png_measure: enough non-white pixels, a colour bar (a column right of the
# plot with many distinct colours), the y axis numbers; --grids, --azimuth
# and --elevation turn the view; an output that is an input is
# refused and the input left as it was; bad options exit 2 with a message.
# The demo's picture (cli_picture_2d) has the colour bar and axes too.
# args: cgrid binary, source dir, data dir, png_measure binary
set -u
cgrid="$1"; src=$(cd "$2" && pwd); measure="$4"
work=$(mktemp -d /tmp/cgrid-cli-plot-XXXXXX)
export CGRID_DEVICE=ref
. "$(dirname "$0")/cli_lib.sh" # fail, run
has() { grep -qF -- "$1" "$2" || { fail "$3: $2 lacks '$1'"; cat "$2"; }; }
# png FILE WIDTH WHAT: a PNG signature and width WIDTH; sets W H NONWHITE BAR DARK RED EDGE
png() {
  sig=$(od -An -tx1 -N8 "$1" 2>/dev/null | tr -d ' \n')
  [ "$sig" = "89504e470d0a1a0a" ] || fail "$3: $1 is not a PNG (signature '$sig')"
  set -- "$1" "$2" "$3" $("$measure" "$1" 2>&1)
  W=${4:-0} H=${5:-0} NONWHITE=${6:-0} BAR=${7:-0} DARK=${8:-0} RED=${9:-0} EDGE=${10:-0}
  [ "$W" = "$2" ] || fail "$3: width $W, expected $2"
}
# above A B: A > B for decimals
above() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a > b) }'; }

# The 3-D case: 9 NACA 0012 sections (41 points, open trailing edge) from
# z = 0 to 3, chord 1 to 0.5, leading edge swept back by 0.4; a twist and a
# bend ramped from root to tip; 300 points in a second box lifted by 0.1.
mkdir -p "$work/in"
awk 'BEGIN {
  ni = 41; nk = 9; pi = atan2(0, -1)
  print 1; print ni, 1, nk
  for (c = 0; c < 3; c++)
    for (k = 0; k < nk; k++)
      for (p = 0; p < ni; p++) {
        z = 3.0 * k / (nk - 1); ch = 1 - 0.5 * z / 3; le = 0.4 * z / 3
        t = p < 20 ? 1 - p / 20 : (p - 20) / 20; x = 0.5 * (1 - cos(pi * t))
        yt = 0.6 * (0.2969 * sqrt(x) - 0.126 * x - 0.3516 * x^2 + 0.2843 * x^3 - 0.1015 * x^4)
        printf "%.6f\n", c == 0 ? le + ch * x : c == 1 ? (p < 20 ? ch * yt : -ch * yt) : z
      }
}' > "$work/in/wing.x"
awk 'BEGIN { srand(7); for (p = 0; p < 300; p++)
  printf "%.5f %.5f %.5f\n", 2.2 + 0.8 * rand(), -0.3 + 0.6 * rand(), 0.1 * p / 30 }' \
  > "$work/in/cloud.pts"
cat > "$work/in/wing.yaml" <<'Y'
geometries:
  - {name: wing, file: wing.x, dim: 3}
  - {name: cloud, file: cloud.pts}
control_grids:
  - name: wing_box
    dims: [11, 7, 9]
    box: {lo: [-0.3, -0.4, -0.2], hi: [1.6, 0.4, 3.3]}
    faces: {imin: design, imax: design, jmin: design, jmax: design, kmax: design}
    algebraic:
      - {name: twist, kind: twist, axis: [0, 0, 1], center: [0.25, 0, 0],
         ramp: {direction: [0, 0, 1], from: 0, to: 3.3}}
      - {name: bend, kind: shear, direction: [0, 1, 0], ramp: {direction: [0, 0, 1], from: 0, to: 3.3}}
  - name: probe_box
    dims: [5, 5, 5]
    box: {lo: [2.0, -0.5, -0.2], hi: [3.2, 0.5, 1.2]}
    faces: {imin: design, imax: design, jmin: design, jmax: design, kmin: design, kmax: design}
    algebraic:
      - {name: lift, kind: translate, direction: [0, 1, 0]}
Y
printf 'twist 0.15\nbend 0.4\nlift 0.1\n' > "$work/in/wing.dv"
case3="$work/in/wing.yaml"
case2="$src/examples/naca0012.yaml"
dv2="$src/examples/naca0012.dv"

# 1. --help says everything
run 0 "plot --help" -- "$cgrid" plot --help
for w in "--dv FILE" "-o, --output FILE.png" "--azimuth DEG" "--elevation DEG" "--width PX" \
  "--grids" "--title TEXT" "--device D" "ignores --azimuth and --elevation" "|perturbation|" "|displacement|" "Lambert" \
  "legend" "colour bar" "painter" "refused with exit 2" "docs/plot.md"; do
  has "$w" "$work/out" "plot --help"
done
run 0 "cgrid help" -- "$cgrid" help
has "plot CASE [--dv FILE] -o FILE.png" "$work/out" "cgrid help lists plot"

# 2. 2-D: the requested width, contours over most of it (bound 0.35; the
# picture has 0.52), a colour bar (>= 100 colours in one column; it has
# about 300), y axis numbers (>= 20 dark pixels in the left 6 %)
run 0 "plot 2-D" -- "$cgrid" plot "$case2" --dv "$dv2" -o "$work/o/n.png" --width 800
has "wrote $work/o/n.png" "$work/out" "plot 2-D lists the picture"
png "$work/o/n.png" 800 "plot 2-D"
above "$NONWHITE" 0.35 || fail "plot 2-D: non-white fraction $NONWHITE <= 0.35"
[ "$BAR" -ge 100 ] || fail "plot 2-D: no colour bar ($BAR colours in a column of the right 11 %)"
[ "$DARK" -ge 20 ] || fail "plot 2-D: no y axis numbers ($DARK dark pixels in the left 6 %)"
[ "$H" -ge 200 ] && [ "$H" -le 800 ] || fail "plot 2-D: height $H outside [200, 800]"
# without --dv: the case as built, the default width 1200
# a 2-D case ignores --azimuth and --elevation, with one warning naming them
run 0 "plot 2-D turned" -- "$cgrid" plot "$case2" -o "$work/o/n1.png" --width 800 --azimuth 30 --elevation=10
has "warning: --azimuth and --elevation ignored: $case2 is a 2-D case" "$work/err" "plot 2-D turned"
[ "$(grep -c warning "$work/err")" = 1 ] || fail "plot 2-D turned: not one warning"
run 0 "plot 2-D elevation" -- "$cgrid" plot "$case2" -o "$work/o/n1.png" --width 800 --elevation 10
has "warning: --elevation ignored: $case2 is a 2-D case" "$work/err" "plot 2-D elevation"
run 0 "plot 3-D elevation" -- "$cgrid" plot "$case3" -o "$work/o/w1.png" --width 800 --elevation 10
grep -q warning "$work/err" && fail "plot 3-D elevation: a warning: $(cat "$work/err")"
run 0 "plot 2-D as built" -- "$cgrid" plot "$case2" -o "$work/o/n0.png"
png "$work/o/n0.png" 1200 "plot 2-D as built"
# the design vector moves the picture: same title and width, > 2 % of the pixels differ
run 0 "plot 2-D titled" -- "$cgrid" plot "$case2" --dv "$dv2" -o "$work/o/t1.png" --width 800 --title T
run 0 "plot 2-D titled, as built" -- "$cgrid" plot "$case2" -o "$work/o/t0.png" --width 800 --title T
d=$("$measure" "$work/o/t1.png" "$work/o/t0.png")
above "$d" 0.02 || fail "plot 2-D: --dv changed only $d of the pixels"
# a volume mesh (examples/su2_naca0012.yaml): its cell edges thin and grey
# over the contours, only its boundary (the airfoil) in the deformed colour:
# under 0.6 % of the pixels red (the airfoil has 0.2 %; red cell edges 2 %)
run 0 "plot SU2 mesh" -- "$cgrid" plot "$src/examples/su2_naca0012.yaml" \
  --dv "$src/examples/su2_naca0012.dv" -o "$work/o/su2.png"
png "$work/o/su2.png" 1200 "plot SU2 mesh"
above 0.006 "$RED" || fail "plot SU2 mesh: $RED of the pixels red (the mesh hides the contours)"
above "$RED" 0.0005 || fail "plot SU2 mesh: $RED of the pixels red (no deformed airfoil)"
[ "$BAR" -ge 100 ] || fail "plot SU2 mesh: no colour bar ($BAR colours in a column of the right 11 %)"

# 3. 3-D: the width, the wing and the cloud (bound 0.06; the picture has
# 0.11), the colour bar; --grids adds lines (at least 0.01 more non-white);
# azimuth and elevation turn the view
run 0 "plot 3-D" -- "$cgrid" plot "$case3" --dv "$work/in/wing.dv" -o "$work/o/w.png" --width 800
png "$work/o/w.png" 800 "plot 3-D"
above "$NONWHITE" 0.06 || fail "plot 3-D: non-white fraction $NONWHITE <= 0.06"
[ "$BAR" -ge 100 ] || fail "plot 3-D: no colour bar ($BAR colours in a column of the right 11 %)"
plain=$NONWHITE
run 0 "plot 3-D --grids" -- "$cgrid" plot "$case3" --dv "$work/in/wing.dv" -o "$work/o/wg.png" \
  --width 800 --grids
png "$work/o/wg.png" 800 "plot 3-D --grids"
above "$NONWHITE" "$(awk -v a="$plain" 'BEGIN { print a + 0.01 }')" ||
  fail "plot 3-D: --grids drew no lines (non-white $plain -> $NONWHITE)"
run 0 "plot 3-D azimuth" -- "$cgrid" plot "$case3" --dv "$work/in/wing.dv" \
  -o "$work/o/wa.png" --width 800 --azimuth 120
# turned: more than 2 % of the pixels above the caption line differ
turned() { d=$("$measure" "$work/o/w.png" "$1"); above "$d" 0.02 || fail "$2 changed only $d of the pixels"; }
turned "$work/o/wa.png" "plot 3-D: --azimuth 120"
run 0 "plot 3-D elevation" -- "$cgrid" plot "$case3" --dv "$work/in/wing.dv" \
  -o "$work/o/we.png" --width 800 --elevation=-60
turned "$work/o/we.png" "plot 3-D: --elevation -60"
# the axis triad's labels inside the picture from straight above and below
# (an axis then points straight down or left): nothing drawn on its edge
for view in "0 90" "90 90" "180 90" "270 90" "0 -90" "90 -90" "180 -90" "270 -90" "35 25"; do
  set -- $view
  run 0 "plot 3-D azimuth $1 elevation $2" -- "$cgrid" plot "$case3" -o "$work/o/v.png" \
    --width 800 --azimuth "$1" --elevation="$2"
  png "$work/o/v.png" 800 "plot 3-D azimuth $1 elevation $2"
  [ "$EDGE" = 0 ] || fail "plot 3-D azimuth $1 elevation $2: $EDGE pixels drawn on the picture's edge"
done
run 0 "plot 3-D as built" -- "$cgrid" plot "$case3" -o "$work/o/w0.png" --width 800
png "$work/o/w0.png" 800 "plot 3-D as built"

# 4. an output that is an input: refused (exit 2) before any work, the
# input unchanged, no temporary left
cp "$case3" "$work/case.copy"
ln -s "$case3" "$work/in/case-link.png"
run 2 "plot onto the case" -- "$cgrid" plot "$case3" -o "$work/in/case-link.png"
has "is the input file" "$work/err" "plot onto the case"
cmp -s "$case3" "$work/case.copy" || fail "plot onto the case changed the case file"
cp "$work/in/wing.dv" "$work/in/dv.png"
run 2 "plot onto the dv file" -- "$cgrid" plot "$case3" --dv "$work/in/dv.png" -o "$work/in/dv.png"
has "is the input file" "$work/err" "plot onto the dv file"
cmp -s "$work/in/wing.dv" "$work/in/dv.png" || fail "plot onto the dv file changed it"
ls -a "$work/in" | grep -q cgrid-tmp && fail "a refused plot left a temporary"

# 5. bad options and inputs: exit 2, a message naming the option
bad() { # bad WHAT MESSAGE -- args...
  what="$1"; msg="$2"; shift 3
  run 2 "$what" -- "$cgrid" plot "$@"
  has "$msg" "$work/err" "$what"
}
bad "width not a number" "--width: expected a number in [200, 8000], got 'abc'" -- \
  "$case2" -o "$work/o/b.png" --width abc
bad "width too small" "--width: expected a number in [200, 8000], got '50'" -- \
  "$case2" -o "$work/o/b.png" --width 50
bad "width not whole" "--width: expected a whole number of pixels, got '640.5'" -- \
  "$case2" -o "$work/o/b.png" --width 640.5
bad "elevation out of range" "--elevation: expected a number in [-90, 90], got '91'" -- \
  "$case3" -o "$work/o/b.png" --elevation 91
bad "azimuth not a number" "--azimuth: expected a number in [-3600, 3600], got 'east'" -- \
  "$case3" -o "$work/o/b.png" --azimuth east
bad "not a png name" "name it FILE.png" -- "$case2" -o "$work/o/b.jpg"
bad "no output" "needs CASE and -o FILE.png" -- "$case2"
bad "no case" "needs CASE and -o FILE.png" -- -o "$work/o/b.png"
bad "unknown option" "unknown option '--colour'" -- "$case2" -o "$work/o/b.png" --colour
printf '0.1\n' > "$work/short.dv"
bad "short design vector" "1 design values given; the model has 16" -- \
  "$case2" --dv "$work/short.dv" -o "$work/o/b.png"
bad "missing case" "nothere.yaml" -- "$work/nothere.yaml" -o "$work/o/b.png"
[ -e "$work/o/b.png" ] && fail "a refused plot wrote its picture"

# 6. the demo's picture (cli_picture_2d): colour bar and axes as well
run 0 "demo" -- "$cgrid" demo -o "$work/demo"
png "$work/demo/naca0012.png" 1200 "demo picture"
[ "$BAR" -ge 100 ] || fail "demo picture: no colour bar ($BAR colours)"
[ "$DARK" -ge 20 ] || fail "demo picture: no y axis numbers ($DARK dark pixels)"

rm -rf "$work"
[ "$fails" = 0 ] && echo "cli_plot_test: all passed"
[ "$fails" = 0 ]
