#!/bin/sh
# The cgrid command's everyday output: `check` lists the design variables
# and warns only where points truly stay put (FFD lattices move points;
# `moves: false` is the user's choice); error messages carry no source
# location unless CGRID_DEBUG=1; curves in VTK are UNSTRUCTURED_GRID files
# of VTK_LINE cells with a `displacement` array, the same from `demo` and
# `deform`.
set -u
cgrid="$1"; src=$(cd "$2" && pwd); data=$(cd "$3" && pwd)
work=$(mktemp -d /tmp/cgrid-cli-small-XXXXXX)
export CGRID_DEVICE=ref
unset CGRID_DEBUG
. "$(dirname "$0")/cli_lib.sh" # fail, run
has() { grep -qF -- "$1" "$work/out" || { fail "$2: output lacks '$1'"; cat "$work/out"; }; }
lacks() { ! grep -qF -- "$1" "$work/out" || { fail "$2: output has '$1'"; cat "$work/out"; }; }

# 1. check lists the names: one line per face, full names for short groups
run 0 "check example" -- "$cgrid" check "$src/examples/naca0012.yaml"
has "  design variables:" "check lists names"
has "    box.jmin.0 box.jmin.1 box.jmin.2 box.jmin.3 box.jmin.4 box.jmin.5" "check lists jmin"
has "    box.jmax.0 box.jmax.1 box.jmax.2 box.jmax.3 box.jmax.4 box.jmax.5" "check lists jmax"
grep 'box.jmin' "$work/out" | grep -q 'box.jmax' && fail "check: jmin and jmax names on one line"
# a face of 30 with one point linked away: ranges; every listing line <= 78 columns
cat > "$work/many.yaml" <<'Y'
geometries:
  - {name: a, naca: "0012", points: 41}
control_grids:
  - name: box
    dims: [41, 11]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      jmin: {type: design, even: 30, direction: [0, 1]}
      jmax: {type: design, even: 8, direction: [0, 1]}
design_variables:
  - {name: camber, link: [box.jmin.1, box.jmax.1]}
Y
run 0 "check many" -- "$cgrid" check "$work/many.yaml"
has "    camber" "check lists a linked name"
has "    box.jmin.{0, 2..29} (29)" "check: a long face as ranges"
has "    box.jmax.0 box.jmax.2 box.jmax.3" "check: a short face in full"
awk 'length($0) > 78 && /^    / { bad = 1 } END { exit bad }' "$work/out" ||
  fail "check: a name line is wider than 78 columns"

# 2. FFD-only case: the lattice moves the sphere, no warning; a lattice
# beside the sphere moves nothing, and that is a warning
cat > "$work/ffd.yaml" <<Y
geometries:
  - {name: sphere, file: $data/meshpoints_sphere_orig.npy}
ffd:
  - {name: lat, control_points: [4, 3, 3], origin: [-70, -60, -50], length: [100, 100, 100]}
Y
run 0 "check FFD-only" -- "$cgrid" check "$work/ffd.yaml"
has "; 0 warning(s)" "FFD-only case warns"
has "lat.0.0.0.x" "FFD names listed"
lacks "do not move" "FFD-only case"
# PyGeM's box holds 3932 of the 7200 points (data/README.md): the rest stay
cat > "$work/ffdpart.yaml" <<Y
geometries:
  - {name: sphere, file: $data/meshpoints_sphere_orig.npy}
ffd:
  - {name: box, prm: $data/parameters_test_ffd_sphere.prm}
Y
run 0 "check FFD box around part" -- "$cgrid" check "$work/ffdpart.yaml"
has "geometry sphere: 3268 of 7200 points lie outside" "FFD box around part of the geometry"
cat > "$work/ffdmiss.yaml" <<Y
geometries:
  - {name: sphere, file: $data/meshpoints_sphere_orig.npy}
ffd:
  - {name: far, control_points: [2, 2, 2], origin: [1000, 1000, 1000], length: [1, 1, 1]}
Y
run 0 "check FFD beside the geometry" -- "$cgrid" check "$work/ffdmiss.yaml"
has "geometry sphere: 7200 of 7200 points lie outside every grid and FFD box" "FFD that misses"
# a volume mesh whose far field stays put: the warning says that is right
run 0 "check SU2 example" -- "$cgrid" check "$src/examples/su2_naca0012.yaml"
has "geometry mesh: 1829 of 5233 points lie outside every grid and FFD box that moves it and do not move (right for a far field beyond a grid's fixed faces" "SU2 far field"

# 3. moves: false is on purpose: no warning; a moved geometry partly outside: warning
cat > "$work/held.yaml" <<'Y'
geometries:
  - {name: wing, naca: "0012", points: 41}
  - {name: spar, naca: "0012", points: 21}
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      jmax: {type: design, even: 4, direction: [0, 1]}
associations:
  - {grid: box, geometry: wing}
  - {grid: box, geometry: spar, moves: false}
Y
run 0 "check held geometry" -- "$cgrid" check "$work/held.yaml"
lacks "warning: geometry spar" "a held geometry warns"
has "; 0 warning(s)" "held geometry"
sed 's/lo: \[-0.25, -0.3\]/lo: [0.5, -0.3]/' "$work/held.yaml" > "$work/part.yaml"
run 0 "check partly outside" -- "$cgrid" check "$work/part.yaml"
has "warning: geometry wing:" "moved geometry partly outside"
grep -q "warning: geometry spar" "$work/out" && fail "held geometry warned when partly outside"

# 5. messages: no C source location, unless CGRID_DEBUG=1
sed 's/dims: \[21, 11\]/dims: [21, eleven]/' "$work/held.yaml" > "$work/bad.yaml"
run 2 "bad case" -- "$cgrid" check "$work/bad.yaml"
grep -qF "bad.yaml:" "$work/err" || fail "bad case: message lacks the file"
grep -qE 'host/|\.c:[0-9]| in [a-z_]+\]' "$work/err" && { fail "user message names C source"; cat "$work/err"; }
CGRID_DEBUG=1 "$cgrid" check "$work/bad.yaml" >"$work/out" 2>"$work/err"
grep -qE '\[[a-z ]+; host/[a-z_0-9/]+\.c:[0-9]+ in [a-z_0-9]+\]' "$work/err" ||
  { fail "CGRID_DEBUG=1: no source location"; cat "$work/err"; }

# 6. curves in VTK: UNSTRUCTURED_GRID, npts-1 VTK_LINE cells (type 3) joining
# consecutive points, CELL_TYPES, POINT_DATA "displacement"
vtk_curve() { # FILE NPTS
  awk -v n="$2" '
    NR == 4 && $0 != "DATASET UNSTRUCTURED_GRID" { bad = "dataset " $0 }
    $1 == "POINTS" { if ($2 != n) bad = "points " $2 }
    $1 == "CELLS" { if ($2 != n - 1 || $3 != 3 * (n - 1)) bad = "cells " $0; sec = "c"; k = 0; next }
    $1 == "CELL_TYPES" { if ($2 != n - 1) bad = "types " $0; sec = "t"; nt = 0; next }
    $1 == "POINT_DATA" { if ($2 != n) bad = "point data " $0; sec = ""; pd = 1; next }
    $1 == "VECTORS" { if ($2 == "displacement" && pd) disp = 1; next }
    sec == "c" { if ($1 != 2 || $2 != k || $3 != k + 1) bad = "cell " k ": " $0; k++ }
    sec == "t" { if ($1 != 3) bad = "cell type " $1; nt++ }
    END { if (!bad && nt != n - 1) bad = nt " cell types"; if (!bad && !disp) bad = "no displacement"
          if (bad) { print bad; exit 1 } }' "$1"
}
run 0 "demo" -- "$cgrid" demo -o "$work/demo"
for f in airfoil_original airfoil_deformed; do
  why=$(vtk_curve "$work/demo/$f.vtk" 201) || fail "demo $f.vtk: $why"
done
run 0 "deform generated airfoil" -- \
  "$cgrid" deform "$src/examples/naca0012.yaml" --dv "$src/examples/naca0012.dv" -o "$work/def"
why=$(vtk_curve "$work/def/airfoil.vtk" 201) || fail "deform airfoil.vtk: $why"
# displacement = deformed - original point (the demo's original airfoil is
# the example's), to 1e-12; and not all zero
awk 'FNR == 1 { f++; s = "" } $1 == "POINTS" { s = "p"; k = 0; next } $1 == "CELLS" { s = ""; next }
     $1 == "VECTORS" { s = "d"; k = 0; next }
     s == "p" { for (c = 1; c <= 3; c++) x[f, k, c] = $c; k++ }
     f == 2 && s == "d" { for (c = 1; c <= 3; c++) { e = $c - (x[2, k, c] - x[1, k, c]); if (e < 0) e = -e
                                                      if (e > 1e-12) bad = 1; if ($c != 0) moved = 1 } k++ }
     END { exit bad || !moved || k != 201 }' "$work/demo/airfoil_original.vtk" "$work/def/airfoil.vtk" ||
  fail "deform airfoil.vtk: displacement is not deformed - original to 1e-12"
# the same object gives the same kind of file from demo and deform
shape() { grep -E '^(DATASET|POINTS|CELLS|CELL_TYPES|POINT_DATA|VECTORS|SCALARS|DIMENSIONS)' "$1"; }
[ "$(shape "$work/demo/airfoil_deformed.vtk")" = "$(shape "$work/def/airfoil.vtk")" ] ||
  fail "demo and deform write different VTK layouts for the airfoil"
[ "$(shape "$work/demo/control_grid.vtk")" = "$(shape "$work/def/grid_box.vtk")" ] ||
  fail "demo and deform write different VTK layouts for the control grid"
# an airfoil read from a file goes through the mesh writer: the same layout
cat > "$work/rae.yaml" <<Y
geometries:
  - {name: rae, file: $data/rae2822.dat}
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.1, -0.15], hi: [1.1, 0.15]}
    faces:
      jmax: {type: design, even: 4, direction: [0, 1]}
Y
printf '0\n0.01\n0.01\n0\n' > "$work/rae.dv"
run 0 "deform file airfoil" -- "$cgrid" deform "$work/rae.yaml" --dv "$work/rae.dv" -o "$work/rae"
np=$(awk '$1 == "POINTS" { print $2 }' "$work/rae/rae.vtk")
why=$(vtk_curve "$work/rae/rae.vtk" "$np") || fail "deform rae.vtk: $why"
[ "$np" -gt 100 ] 2>/dev/null || fail "rae.vtk has '$np' points"

rm -rf "$work"
[ "$fails" = 0 ] && echo "cli_small_test: all checks passed"
exit "$fails"
