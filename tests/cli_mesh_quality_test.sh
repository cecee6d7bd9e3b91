#!/bin/sh
# cgrid deform checks every element before it writes: the SU2 example
# (every mesh point moves) deforms to a mesh whose triangles this script
# recomputes itself from the written .su2 and finds none inverted; a design
# vector that inverts is refused (exit 2, nothing written, earlier files
# untouched); --allow-inverted writes; moving only the wall inverts the
# trailing-edge triangles; cgrid check --dv gives the step at which the
# first triangle flips, checked on both sides of it. Inverted means a
# signed area ratio (written / input) <= 0; ratios are computed in awk from
# the 17-digit coordinates of the files, the nearest to 0 below is 5e-5.
set -u
cgrid="$1"; src=$(cd "$2" && pwd); data=$(cd "$3" && pwd)
work=$(mktemp -d /tmp/cgrid-quality-XXXXXX)
export CGRID_DEVICE=ref
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
expect() { # expect RC DESCRIPTION NEEDLE -- command...
  want="$1"; what="$2"; needle="$3"; shift 4
  "$@" >"$work/out" 2>"$work/err"; rc=$?
  if [ "$rc" != "$want" ]; then fail "$what: exit $rc, expected $want"; cat "$work/out" "$work/err"; return; fi
  if [ -n "$needle" ] && ! grep -qF -- "$needle" "$work/out" "$work/err"; then
    fail "$what: output lacks '$needle'"; cat "$work/out" "$work/err"
  fi
}
# Signed triangle areas of a 2-D SU2 file against the input mesh, element by
# element: prints "INVERTED WORST ELEMENT"; exit 3 on a non-triangle.
areas() { # areas WRITTEN.su2
  awk '
    FNR == 1 { file++; sec = "" }
    {
      l = $0; sub(/%.*/, "", l)
      if (l ~ /^[ \t]*$/) next
      if (l ~ /NELEM=/) { split(l, a, "="); n = a[2] + 0; sec = "e"; k = 0; ne[file] = n; next }
      if (l ~ /NPOIN=/) { split(l, a, "="); split(a[2], b, " "); n = b[1] + 0; sec = "p"; k = 0; next }
      if (l ~ /=/) { sec = ""; next }
      if (sec == "e" && k < n) {
        split(l, f, " "); if (f[1] != 5) other++
        t0[file, k] = f[2]; t1[file, k] = f[3]; t2[file, k] = f[4]; k++; next
      }
      if (sec == "p" && k < n) { split(l, f, " "); X[file, k] = f[1]; Y[file, k] = f[2]; k++ }
    }
    END {
      if (other || ne[1] != ne[2] || ne[1] == 0) exit 3
      bad = 0; worst = 1e300
      for (e = 0; e < ne[1]; e++) {
        if (t0[1, e] != t0[2, e] || t1[1, e] != t1[2, e] || t2[1, e] != t2[2, e]) exit 3
        i = t0[1, e]; j = t1[1, e]; m = t2[1, e]
        for (g = 1; g <= 2; g++)
          A[g] = (X[g, j] - X[g, i]) * (Y[g, m] - Y[g, i]) - (X[g, m] - X[g, i]) * (Y[g, j] - Y[g, i])
        r = A[2] / A[1]
        if (r <= 0) bad++
        if (r < worst) { worst = r; we = e }
      }
      printf "%d %.6g %d\n", bad, worst, we
    }' "$data/mesh_NACA0012_inv.su2" "$1"
}
scaled() { # scaled FACTOR > FILE: the example vector times FACTOR
  awk -v s="$1" '/^#/ { next } NF == 2 { printf "%s %.17g\n", $1, $2 * s }' "$src/examples/su2_naca0012.dv"
}
ex="$src/examples/su2_naca0012.yaml"

# the example: every element kept, by cgrid and by this script's own areas
expect 0 "example deform" "none inverted" -- "$cgrid" deform "$ex" --dv "$src/examples/su2_naca0012.dv" -o "$work/ok"
set -- $(areas "$work/ok/mesh.su2") x
if [ "$1" != 0 ] || ! awk -v w="$2" 'BEGIN { exit !(w > 0.5) }'; then
  fail "example mesh: $1 inverted triangles, worst ratio $2 (want 0 and > 0.5)"
fi
# the volume moved with the wall: points off the airfoil marker moved,
# none outside the control grid's box [-0.6, 1.65] x [-0.45, 0.45]
set -- $(awk 'FNR == 1 { f++ } /NPOIN=/ { p = 1; k = 0; next } /=/ { p = 0 }
              p && !/^%/ && NF >= 2 {
                if (f == 1) { X[k] = $1 + 0; Y[k] = $2 + 0 }
                else if (X[k] != $1 + 0 || Y[k] != $2 + 0) {
                  n++; if (X[k] < -0.6 || X[k] > 1.65 || Y[k] < -0.45 || Y[k] > 0.45) out++
                }
                k++
              }
              END { print n + 0, out + 0 }' "$data/mesh_NACA0012_inv.su2" "$work/ok/mesh.su2")
[ "$1" -gt 1000 ] && [ "$2" = 0 ] ||
  fail "move: all moved $1 points, $2 outside the grid (want more than the 200 of the wall, none outside)"

# check --dv: the step, confirmed just below (no triangle flipped) and
# just above it (one flipped) by this script's areas
expect 0 "check --dv" "the first inverts at t = " -- "$cgrid" check "$ex" --dv "$src/examples/su2_naca0012.dv"
step=$(sed -n 's/.*the first inverts at t = \([0-9.e+-]*\):.*/\1/p' "$work/out")
[ -n "$step" ] || fail "check --dv printed no step"
for side in below above; do
  f=$(awk -v t="${step:-1}" -v s=$side 'BEGIN { printf "%.17g", t * (s == "below" ? 0.999 : 1.001) }')
  scaled "$f" > "$work/$side.dv"
  "$cgrid" deform "$ex" --dv "$work/$side.dv" -o "$work/$side" --allow-inverted >/dev/null 2>&1 ||
    fail "deform at $f times the vector ($side the step) failed"
  set -- $(areas "$work/$side/mesh.su2") x
  if [ $side = below ] && [ "$1" != 0 ]; then fail "$1 triangles inverted below the step ($f)"; fi
  if [ $side = above ] && [ "$1" = 0 ]; then fail "no triangle inverted above the step ($f)"; fi
done

# an inverting vector (20 times the example) is refused: exit 2, the
# geometry, element, place and ratio named, nothing written, earlier files
# left as they were
scaled 20 > "$work/big.dv"
expect 2 "inverting vector refused" "geometry 'mesh':" -- "$cgrid" deform "$ex" --dv "$work/big.dv" -o "$work/new"
grep -q "elements inverted; the worst, element [0-9]* (triangle) near (.*), has deformed/original signed measure -[0-9.e]*; no output written" "$work/err" ||
  fail "refusal message: $(cat "$work/err")"
[ -e "$work/new" ] && fail "a refused deform created its output folder"
mkdir -p "$work/old" && echo "earlier result" > "$work/old/mesh.su2"
expect 2 "inverting vector, folder in use" "no output written" -- "$cgrid" deform "$ex" --dv "$work/big.dv" -o "$work/old"
[ "$(ls "$work/old")" = "mesh.su2" ] && [ "$(cat "$work/old/mesh.su2")" = "earlier result" ] ||
  fail "a refused deform changed the output folder: $(ls "$work/old")"
# --allow-inverted writes, with a warning, and the file holds the inversions
expect 0 "--allow-inverted" "writing anyway (--allow-inverted)" -- "$cgrid" deform "$ex" --dv "$work/big.dv" -o "$work/old" --allow-inverted
n_cgrid=$(sed -n "s/.*geometry 'mesh': \([0-9]*\) of .*/\1/p" "$work/err")
set -- $(areas "$work/old/mesh.su2") x
[ "$1" != 0 ] && [ "$1" = "$n_cgrid" ] || fail "--allow-inverted: the file has $1 inverted triangles, cgrid said '$n_cgrid'"

# moving only the wall: the seven trailing-edge triangles cgrid names are
# the ones this script finds
cat > "$work/wall.yaml" <<Y
geometries:
  - {name: mesh, file: $data/mesh_NACA0012_inv.su2, markers: [airfoil], move: markers}
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.1, -0.2], hi: [1.1, 0.2]}
    faces:
      jmin: {type: design, even: 6, direction: [0, 1]}
      jmax: {type: design, even: 6, direction: [0, 1]}
Y
printf '0\n0\n0\n0\n0\n0\n0\n0.01\n0.02\n0.02\n0.01\n0\n' > "$work/wall.dv"
expect 2 "wall only refused" "7 of 10216 elements inverted; the worst, element 1014 (triangle)" -- \
  "$cgrid" deform "$work/wall.yaml" --dv "$work/wall.dv" -o "$work/wall"
[ -e "$work/wall" ] && fail "the refused wall-only deform wrote $(ls "$work/wall")"
"$cgrid" deform "$work/wall.yaml" --dv "$work/wall.dv" -o "$work/wall" --allow-inverted >/dev/null 2>&1 ||
  fail "wall only with --allow-inverted failed"
set -- $(areas "$work/wall/mesh.su2") x
[ "$1" = 7 ] && [ "$3" = 1014 ] || fail "wall only: this script finds $1 inverted, the worst $3 (cgrid: 7, 1014)"

# the key: a bad value names the file, the line and the key
sed 's/move: markers/move: walls/' "$work/wall.yaml" > "$work/badmove.yaml"
expect 2 "bad move value" "badmove.yaml:2: geometries[0].move: expected one of all, markers, got 'walls'" -- \
  "$cgrid" check "$work/badmove.yaml"
sed 's/, move: markers/, move: all/' "$work/wall.yaml" > "$work/allmk.yaml"
expect 2 "move: all with markers" "no 'markers' with 'move: all'" -- "$cgrid" check "$work/allmk.yaml"
sed 's/markers: \[airfoil\], //' "$work/wall.yaml" > "$work/nomk.yaml"
expect 2 "move: markers without markers" "'move: markers' together with a 'markers: [...]' list" -- \
  "$cgrid" check "$work/nomk.yaml"

rm -rf "$work"
[ "$fails" = 0 ] && echo "cli_mesh_quality_test: all checks passed"
exit "$fails"
