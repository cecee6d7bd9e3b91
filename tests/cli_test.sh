#!/bin/sh
# The cgrid command: exit codes (0 ok, 2 bad input), messages that name the
# file and line, and no output at all from a failed run.
set -u
cgrid="$1"; src=$(cd "$2" && pwd); data=$(cd "$3" && pwd)
work=$(mktemp -d /tmp/cgrid-cli-XXXXXX)
export CGRID_DEVICE=ref  # the cache counts below assume no kernel binaries
fails=0
expect() { # expect RC DESCRIPTION NEEDLE -- command...
  want="$1"; what="$2"; needle="$3"; shift 4
  "$@" >"$work/out" 2>"$work/err"; rc=$?
  if [ "$rc" != "$want" ]; then
    echo "FAIL: $what: exit $rc, expected $want"; cat "$work/err"; fails=$((fails + 1)); return
  fi
  if [ -n "$needle" ] && ! grep -qF -- "$needle" "$work/out" "$work/err"; then
    echo "FAIL: $what: output lacks '$needle'"; cat "$work/out" "$work/err"; fails=$((fails + 1))
  fi
}
no_output() { # the folder must not exist or be empty
  if [ -d "$1" ] && [ -n "$(ls -A "$1")" ]; then
    echo "FAIL: $2: a failed run left files in $1: $(ls "$1")"; fails=$((fails + 1))
  fi
}

expect 0 "help" "commands:" -- "$cgrid" help
expect 2 "unknown command" "unknown command" -- "$cgrid" frobnicate
for c in info demo check build deform ffd cache jacobian vjp fit; do expect 0 "$c --help" "usage: cgrid $c" -- "$cgrid" $c --help; done
expect 0 "check example" "16 design variables" -- "$cgrid" check "$src/examples/naca0012.yaml"
expect 0 "deform example" "wrote $work/ok/airfoil.dat" -- \
  "$cgrid" deform "$src/examples/naca0012.yaml" --dv "$src/examples/naca0012.dv" -o "$work/ok"
[ -s "$work/ok/airfoil.vtk" ] && [ -s "$work/ok/grid_box.vtk" ] || { echo "FAIL: deform outputs missing"; fails=$((fails + 1)); }
# the same case table-free: says so, and writes the same airfoil to 1e-9
{ cat "$src/examples/naca0012.yaml"; printf 'table: {mode: free}\n'; } > "$work/free.yaml"
expect 0 "table-free check" "(runs table-free)" -- "$cgrid" check "$work/free.yaml"
expect 0 "table-free build" "grid box: table-free" -- "$cgrid" build "$work/free.yaml"
expect 0 "table-free deform" "wrote $work/free/airfoil.dat" -- \
  "$cgrid" deform "$work/free.yaml" --dv "$src/examples/naca0012.dv" -o "$work/free"
if ! awk 'NR == FNR { a[FNR] = $0; next }
          { split(a[FNR], x); for (i = 1; i <= NF; i++) { d = $i - x[i]; if (d > 1e-9 || d < -1e-9) bad = 1 } }
          END { exit bad }' "$work/ok/airfoil.dat" "$work/free/airfoil.dat"; then
  echo "FAIL: table-free airfoil differs from table mode by more than 1e-9"; fails=$((fails + 1))
fi
printf 'table: {mode: sometimes}\n' | cat "$src/examples/naca0012.yaml" - > "$work/badmode.yaml"
expect 2 "bad table mode" "table.mode" -- "$cgrid" check "$work/badmode.yaml"

# bad design vectors: exit 2, nothing written
printf '1\n2\n' > "$work/short.dv"
expect 2 "dv wrong count" "2 design values given; the model has 16" -- \
  "$cgrid" deform "$src/examples/naca0012.yaml" --dv "$work/short.dv" -o "$work/o1"
no_output "$work/o1" "dv wrong count"
printf '0\n0\n0\nnan\n' > "$work/nan.dv"
expect 2 "dv NaN" "nan.dv:4" -- "$cgrid" deform "$src/examples/naca0012.yaml" --dv "$work/nan.dv" -o "$work/o2"
no_output "$work/o2" "dv NaN"

# bad case files
cat > "$work/type.yaml" <<'Y'
geometries:
  - {name: a, naca: "0012"}
control_grids:
  - name: box
    dims: [21, eleven]
    box: {lo: [0, 0], hi: [1, 1]}
Y
expect 2 "YAML wrong type" "type.yaml:5: control_grids[0].dims[1]: expected an integer >= 2" -- "$cgrid" check "$work/type.yaml"
sed 's/dims: \[21, eleven\]/dims: [21, 11]\n    colour: red/' "$work/type.yaml" > "$work/key.yaml"
expect 2 "unknown key" "unknown key 'colour'" -- "$cgrid" check "$work/key.yaml"
expect 2 "missing case" "cannot open case file" -- "$cgrid" check "$work/none.yaml"

case_with() { # case_with NAME GEOMETRY-LINE: a case around one geometry
  { echo "geometries:"; echo "  - $2"; cat <<'Y'
control_grids:
  - name: box
    dims: [5, 5, 5]
    box: {lo: [-1, -1, -1], hi: [2, 2, 2]}
Y
  } > "$work/$1"
}
printf 'solid x\n' > "$work/x.stl"; head -c 84 /dev/zero > "$work/bad.stl"
printf '\003\000\000\000' | dd of="$work/bad.stl" bs=1 seek=80 conv=notrunc 2>/dev/null
case_with stl.yaml "{name: s, file: bad.stl}"
expect 2 "STL wrong triangle count" "header says 3 triangles" -- "$cgrid" check "$work/stl.yaml"
echo "not cgns" > "$work/fake.cgns"
case_with cgns.yaml "{name: c, file: fake.cgns}"
expect 2 "not CGNS" "not a CGNS file" -- "$cgrid" check "$work/cgns.yaml"
cat > "$work/su2.yaml" <<Y
geometries:
  - {name: m, file: $data/mesh_NACA0012_inv.su2, markers: [wing]}
control_grids:
  - {name: box, dims: [5, 5], box: {lo: [-1, -1], hi: [2, 1]}}
Y
expect 2 "SU2 missing marker" "no marker 'wing' (markers: airfoil, farfield)" -- "$cgrid" check "$work/su2.yaml"
printf '\010\000\000\000\003\000\000\000\002\000\000\000\010\000\000\000\140\000\000\000' > "$work/trunc.x"
cat > "$work/p3d.yaml" <<'Y'
geometries:
  - {name: a, naca: "0012"}
control_grids:
  - {name: g, file: trunc.x}
Y
expect 2 "truncated Plot3D" "fit no binary Plot3D layout" -- "$cgrid" check "$work/p3d.yaml"

# never overwrite an input
mkdir -p "$work/in" && cp "$data/rae2822.dat" "$work/in/rae.dat"
cat > "$work/in/case.yaml" <<'Y'
geometries:
  - {name: rae, file: rae.dat}
control_grids:
  - name: box
    dims: [9, 7]
    box: {lo: [-0.1, -0.2], hi: [1.1, 0.2]}
    faces: {jmax: {type: design, even: 2, direction: [0, 1]}}
Y
printf '0.1\n0.1\n' > "$work/in/up.dv"
expect 2 "input not overwritten" "is the input file" -- \
  "$cgrid" deform "$work/in/case.yaml" --dv "$work/in/up.dv" -o "$work/in"
cmp -s "$data/rae2822.dat" "$work/in/rae.dat" || { echo "FAIL: the input was changed"; fails=$((fails + 1)); }

# blocking: fixed points across the whole grid cut the upper face off
cat > "$work/blocked.yaml" <<'Y'
geometries:
  - {name: a, naca: "0012", points: 41}
control_grids:
  - name: box
    dims: [11, 7]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces: {jmax: {type: design, even: 3, direction: [0, 1]}}
fixed_points:
  - {geometry: a, range: [0, 20]}
Y
expect 0 "blocking warning" "move no point" -- "$cgrid" check "$work/blocked.yaml"

# interior variables, a whole-geometry selection, an empty selection warns
cat > "$work/interior.yaml" <<'Y'
geometries:
  - {name: a, naca: "0012", points: 41}
  - {name: b, naca: "0012", points: 21}
control_grids:
  - name: box
    dims: [11, 7]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    interior:
      - {name: hump, nodes: [[5, 5]], direction: [0, 1]}
associations:
  - {grid: box, geometry: a}
  - {grid: box, geometry: b, moves: false}
fixed_points:
  - {geometry: b, all: true}
  - {geometry: a, box: {lo: [5, 5], hi: [6, 6]}}
Y
expect 0 "interior check" "selects no point of geometry 'a'" -- "$cgrid" check "$work/interior.yaml"
grep -q "1 design variables" "$work/out" || { echo "FAIL: interior DV not counted"; fails=$((fails + 1)); }

# a thickness check refuses a design vector that squeezes the airfoil flat
sed 's/^geometries:/checks:\n  - {min_gap: {geometry: airfoil, a: {range: [10, 90]}, b: {range: [110, 190]}, at_least: 0.005}}\ngeometries:/' \
  "$src/examples/naca0012.yaml" > "$work/gap.yaml"
awk 'BEGIN { for (i = 0; i < 8; i++) print 0.2; for (i = 0; i < 8; i++) print -0.2 }' > "$work/squeeze.dv"
expect 2 "gap check" "below at_least 0.005" -- "$cgrid" deform "$work/gap.yaml" --dv "$work/squeeze.dv" -o "$work/o7"
no_output "$work/o7" "gap check"
expect 0 "gap check passes" "wrote" -- "$cgrid" deform "$work/gap.yaml" --dv "$src/examples/naca0012.dv" -o "$work/o8"

# linked design variables and bounds
cat > "$work/linked.yaml" <<'Y'
geometries:
  - {name: a, naca: "0012", points: 41}
control_grids:
  - name: box
    dims: [11, 7]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces: {jmax: {type: design, even: 3, direction: [0, 1]}}
design_variables:
  - {name: bump, link: [box.jmax.0, {dv: box.jmax.1, scale: 2}, box.jmax.2], lower: 0, upper: 0.05}
Y
expect 0 "linked check" "1 design variables" -- "$cgrid" check "$work/linked.yaml"
printf 'bump 0.2
' > "$work/high.dv"
expect 2 "outside bounds" "bump = 0.2 is outside its bounds [0, 0.05]" -- \
  "$cgrid" deform "$work/linked.yaml" --dv "$work/high.dv" -o "$work/o3"
no_output "$work/o3" "outside bounds"
printf 'bump 0.02
' > "$work/ok.dv"
expect 0 "linked deform" "wrote" -- "$cgrid" deform "$work/linked.yaml" --dv "$work/ok.dv" -o "$work/o4"

# PyGeM's parameter file through cgrid's FFD
expect 0 "ffd on PyGeM data" "3932 of 7200 points moved" -- \
  "$cgrid" ffd "$data/parameters_test_ffd_sphere.prm" "$data/meshpoints_sphere_orig.npy" -o "$work/mod.npy"
[ -s "$work/mod.npy" ] || { echo "FAIL: ffd wrote no output"; fails=$((fails + 1)); }
expect 2 "ffd missing prm" "cannot open PyGeM parameter file" -- \
  "$cgrid" ffd "$work/none.prm" "$data/meshpoints_sphere_orig.npy" -o "$work/x.npy"
[ -e "$work/x.npy" ] && { echo "FAIL: failed ffd wrote output"; fails=$((fails + 1)); }

# sensitivities from the command line
expect 0 "jacobian npy" "402 x 16" -- "$cgrid" jacobian "$src/examples/naca0012.yaml" -o "$work/J.npy"
head -c 80 "$work/J.npy" | grep -q "'shape': (402, 16)" || { echo "FAIL: J.npy header"; fails=$((fails + 1)); }
expect 0 "jacobian sparse" "nonzeros" -- "$cgrid" jacobian "$src/examples/naca0012.yaml" -o "$work/J.coo"
expect 0 "jacobian csv" "written" -- "$cgrid" jacobian "$src/examples/naca0012.yaml" -o "$work/J.csv"
[ "$(head -1 "$work/J.csv" | tr ',' '\n' | wc -l)" = 19 ] || { echo "FAIL: J.csv header"; fails=$((fails + 1)); }
awk 'BEGIN { for (i = 0; i < 201; i++) print 0, 1 }' > "$work/seed.txt"
expect 0 "vjp" "16 design variables" -- "$cgrid" vjp "$src/examples/naca0012.yaml" --seed "$work/seed.txt" -o "$work/g.dv"
expect 0 "vjp output is a design-vector file" "wrote" -- \
  "$cgrid" deform "$src/examples/naca0012.yaml" --dv "$work/g.dv" -o "$work/o5"
head -5 "$work/seed.txt" > "$work/short_seed.txt"
expect 2 "vjp seed count" "has 5 rows of 2 values" -- \
  "$cgrid" vjp "$src/examples/naca0012.yaml" --seed "$work/short_seed.txt" -o "$work/g2.dv"

# inverse design: fit the example to its own deformation, recover the vector
"$cgrid" deform "$src/examples/naca0012.yaml" --dv "$src/examples/naca0012.dv" -o "$work/o6" >/dev/null 2>&1
expect 0 "fit" "RMS gradient" -- "$cgrid" fit "$src/examples/naca0012.yaml" --target "airfoil=$work/o6/airfoil.dat" -o "$work/fit"
[ -s "$work/fit/fit.dv" ] && [ -s "$work/fit/airfoil.dat" ] || { echo "FAIL: fit outputs"; fails=$((fails + 1)); }
expect 0 "fit to a curve" "RMS gradient" -- "$cgrid" fit "$src/examples/naca0012.yaml" --curve --target "airfoil=$data/naca0012.dat" -o "$work/fitc"
expect 2 "fit wrong target" "needs the same points" -- "$cgrid" fit "$src/examples/naca0012.yaml" --target "airfoil=$work/short_seed.txt"

# the caches: listed, then cleared
export XDG_CACHE_HOME="$work/cache"
expect 0 "build fills the table cache" "built" -- "$cgrid" build "$src/examples/naca0012.yaml"
expect 0 "cache list" "total 1 entries" -- "$cgrid" cache list
expect 0 "cache clear" "removed 1 entries" -- "$cgrid" cache clear
expect 0 "cache empty" "total 0 entries" -- "$cgrid" cache list
expect 2 "cache bad verb" "expected 'list', 'clear' or 'warm'" -- "$cgrid" cache purge

rm -rf "$work"
[ "$fails" = 0 ] && echo "cli_test: all checks passed"
exit "$fails"
