#!/bin/sh
# Untrusted input: sizes from case files and file headers at 1e9, 2^32+21
# and 2^63 fail at once (exit 2, "too large" or the file's own bound) in
# under a second and 200 MB; bad inputs name the right file, line or key
# and leave no output.
set -u
cgrid="$1"; src=$(cd "$2" && pwd)
work=$(mktemp -d /tmp/cgrid-limits-XXXXXX)
export CGRID_DEVICE=ref XDG_CACHE_HOME="$work/cache" # no table from an earlier run
fails=0
TIME=/usr/bin/time
[ -x "$TIME" ] || { echo "SKIP: no /usr/bin/time to measure the peak RSS"; exit 77; }
# expect RC DESCRIPTION NEEDLE -- command...: exit code, message, and at most
# $secs_max s (1; sanitizer builds 5) and 200 MB (GNU time: elapsed seconds,
# peak RSS in KB)
secs_max="${CGRID_LIMITS_SECONDS:-1}"
expect() {
  want="$1"; what="$2"; needle="$3"; shift 4
  "$TIME" -f "%e %M" -o "$work/time" "$@" >"$work/out" 2>"$work/err"; rc=$?
  set -- $(tail -1 "$work/time")
  secs="$1"; kb="$2"
  if [ "$rc" != "$want" ]; then
    echo "FAIL: $what: exit $rc, expected $want"; cat "$work/out" "$work/err"; fails=$((fails + 1)); return
  fi
  if [ -n "$needle" ] && ! grep -qF -- "$needle" "$work/out" "$work/err"; then
    echo "FAIL: $what: output lacks '$needle'"; cat "$work/out" "$work/err"; fails=$((fails + 1)); return
  fi
  if [ "$want" = 2 ] && ! awk -v s="$secs" -v m="$secs_max" -v k="$kb" 'BEGIN { exit !(s < m && k < 200 * 1024) }'; then
    echo "FAIL: $what: took $secs s and $kb KB (limits $secs_max s, 200 MB)"; fails=$((fails + 1)); return
  fi
  echo "ok: $what ($secs s, $kb KB)"
}
no_output() { # the folder must not exist or be empty
  if [ -d "$1" ] && [ -n "$(ls -A "$1")" ]; then
    echo "FAIL: $2: a failed run left files in $1: $(ls "$1")"; fails=$((fails + 1))
  fi
}
# case NAME: a NACA 0012 in a 21x11 box with 4 design variables a face; stdin
# adds keys (top level) or replaces the grid (GRID=...).
head_geom='geometries:
  - {name: airfoil, naca: "0012", points: 21}'
grid() { # grid DIMS FACES
  printf 'control_grids:\n  - name: box\n    dims: %s\n    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}\n' "$1"
  [ -n "${2:-}" ] && printf '    faces:\n      jmin: %s\n' "$2"
}
ok_faces='{type: design, even: 4, direction: [0, 1]}'

for n in 1000000000 4294967317 9223372036854775808; do
  { echo "$head_geom"; grid "[$n, 11]"; } > "$work/dims_$n.yaml"
  expect 2 "dims [$n, 11]" "too large" -- "$cgrid" check "$work/dims_$n.yaml"
  { echo "$head_geom"; grid "[21, 11]" "{type: design, even: $n, direction: [0, 1]}"; } > "$work/even_$n.yaml"
  expect 2 "even: $n" "faces.jmin.even" -- "$cgrid" check "$work/even_$n.yaml"
  grep -qF "too large" "$work/err" || { echo "FAIL: even: $n: not 'too large'"; fails=$((fails + 1)); }
  { printf 'geometries:\n  - {name: airfoil, naca: "0012", points: %s}\n' "$n"; grid "[21, 11]" "$ok_faces"; } > "$work/pts_$n.yaml"
  expect 2 "naca points: $n" "too large" -- "$cgrid" check "$work/pts_$n.yaml"
  # NPY shape (n, 3) over 48 bytes of data
  python3 - "$work/shape_$n.npy" "$n" <<'PY' 2>/dev/null || printf '' > "$work/shape_$n.npy"
import sys
d = "{'descr': '<f8', 'fortran_order': False, 'shape': (%s, 3), }" % sys.argv[2]
d += " " * ((64 - (10 + len(d) + 1) % 64) % 64) + "\n"
open(sys.argv[1], "wb").write(b"\x93NUMPY\x01\x00" + len(d).to_bytes(2, "little") + d.encode() + b"\0" * 48)
PY
  printf 'geometries:\n  - {name: s, file: shape_%s.npy}\nffd:\n  - {name: f, control_points: [2, 2, 2], origin: [0, 0, 0], length: [1, 1, 1]}\n' "$n" > "$work/npy_$n.yaml"
  expect 2 "npy shape ($n, 3)" "shape_$n.npy: shape ($n, 3)" -- "$cgrid" check "$work/npy_$n.yaml"
  # SU2 counts: NPOIN and NELEM
  printf 'NDIME= 2\nNELEM= 0\nNPOIN= %s\n0 0\n1 0\n' "$n" > "$work/npoin_$n.su2"
  printf 'geometries:\n  - {name: m, file: npoin_%s.su2}\n' "$n" > "$work/npoin_$n.yaml"; grid "[21, 11]" "$ok_faces" >> "$work/npoin_$n.yaml"
  expect 2 "SU2 NPOIN= $n" "npoin_$n.su2:3" -- "$cgrid" check "$work/npoin_$n.yaml"
  printf 'NDIME= 2\nNELEM= %s\n3 0 1\n' "$n" > "$work/nelem_$n.su2"
  sed "s/npoin_/nelem_/" "$work/npoin_$n.yaml" > "$work/nelem_$n.yaml"
  expect 2 "SU2 NELEM= $n" "nelem_$n.su2:2" -- "$cgrid" check "$work/nelem_$n.yaml"
  # Plot3D ASCII block size n x 11 with a few values
  printf '%s 11\n0 1 2 3\n' "$n" > "$work/p3d_$n.x"
  printf 'geometries:\n  - {name: p, file: p3d_%s.x}\n' "$n" > "$work/p3d_$n.yaml"; grid "[21, 11]" "$ok_faces" >> "$work/p3d_$n.yaml"
  expect 2 "Plot3D block $n x 11" "p3d_$n.x" -- "$cgrid" check "$work/p3d_$n.yaml"
  # FFD lattice
  printf 'geometries:\n  - {name: s, file: %s}\nffd:\n  - {name: f, control_points: [%s, 2, 2], origin: [0, 0, 0], length: [1, 1, 1]}\n' \
    "$work/ok.pts" "$n" > "$work/ffd_$n.yaml"
  printf '0 0 0\n0.5 0.5 0.5\n' > "$work/ok.pts"
  expect 2 "FFD control points $n" "ffd[0]" -- "$cgrid" check "$work/ffd_$n.yaml"
done
# STL: the triangle count is 32 bits; 1e9 triangles in a 134-byte file
python3 -c "
import struct,sys; open(sys.argv[1],'wb').write(b'x'*80 + struct.pack('<I', 1000000000) + b'\0'*50)" "$work/big.stl"
printf 'geometries:\n  - {name: s, file: big.stl}\nffd:\n  - {name: f, control_points: [2, 2, 2], origin: [0, 0, 0], length: [1, 1, 1]}\n' > "$work/stl.yaml"
expect 2 "STL 1e9 triangles" "big.stl: binary STL header says 1000000000 triangles" -- "$cgrid" check "$work/stl.yaml"

# the limits themselves: lowered on the command line, a small case fails
expect 2 "--max-nodes=100" "limit 100 nodes" -- "$cgrid" check "$src/examples/naca0012.yaml" --max-nodes=100
expect 2 "--max-points=100" "limit 100 points" -- "$cgrid" check "$src/examples/naca0012.yaml" --max-points 100
expect 2 "--max-nodes=abc" "expected a positive integer" -- "$cgrid" check "$src/examples/naca0012.yaml" --max-nodes=abc
expect 0 "default limits" "16 design variables" -- "$cgrid" check "$src/examples/naca0012.yaml"

# files that never end: a device, a line of 17 MB, a NUL inside a number
printf 'geometries:\n  - {name: z, file: /dev/zero, format: points}\n' > "$work/zero.yaml"; grid "[21, 11]" "$ok_faces" >> "$work/zero.yaml"
expect 2 "/dev/zero as a geometry" "'/dev/zero' is not a regular file" -- "$cgrid" check "$work/zero.yaml"
head -c 17000000 /dev/zero | tr '\0' '1' > "$work/long.xyz"
sed 's#/dev/zero#long.xyz#' "$work/zero.yaml" > "$work/long.yaml"
expect 2 "a 17 MB line" "long.xyz:1: line longer than" -- "$cgrid" check "$work/long.yaml"
printf '0.\0001 0\n1 0\n' > "$work/nul.xyz"
sed 's#/dev/zero#nul.xyz#' "$work/zero.yaml" > "$work/nul.yaml"
expect 2 "NUL in a number" "nul.xyz:1: a NUL byte" -- "$cgrid" check "$work/nul.yaml"
python3 -c "print('geometries: ' + '[' * 100000 + ']' * 100000)" > "$work/deep.yaml"
expect 2 "YAML nested 100000 deep" "deep.yaml:1: lists and mappings nested deeper than 64" -- "$cgrid" check "$work/deep.yaml"

# nonsense settings
{ echo "$head_geom"; grid "[21, 11]" "{type: design, even: 4, stations: [0.5], direction: [0, 1]}"; } > "$work/both.yaml"
expect 2 "stations and even" "both.yaml:8: control_grids[0].faces.jmin.even: expected either 'stations' or 'even'" -- "$cgrid" check "$work/both.yaml"
{ echo "$head_geom"; grid "[21, 11]" "{type: design, even: 4, direction: {geometry_normal: wing}}"; } > "$work/gn.yaml"
expect 2 "unknown geometry_normal" "faces.jmin.direction.geometry_normal: control grid 'box': face jmin: direction geometry_normal names no geometry 'wing'" -- "$cgrid" check "$work/gn.yaml"
{ echo "$head_geom"; grid "[21, 11]" "{type: design, even: 4, direction: sideways}"; } > "$work/dirw.yaml"
expect 2 "unknown direction word" "faces.jmin.direction: expected one of normal, tangent_a, tangent_b" -- "$cgrid" check "$work/dirw.yaml"
{ echo "$head_geom"; grid "[21, 11]" "$ok_faces"; } > "$work/ok.yaml"
{ cat "$work/ok.yaml"; printf 'design_variables:\n  - {name: t, link: [{dv: box.jmin.0, scale: 1e300}, {dv: box.jmin.1, scale: 1e300}]}\n'; } > "$work/inf.yaml"
printf 't 1e300\nbox.jmin.2 0\nbox.jmin.3 0\n' > "$work/huge.dv"
expect 2 "deformation to inf" "to a NaN or infinite coordinate" -- "$cgrid" deform "$work/inf.yaml" --dv "$work/huge.dv" -o "$work/o_inf"
no_output "$work/o_inf" "deformation to inf"
printf '0.01\n0.01\n0.01\n0.01\n' > "$work/small.dv"
{ echo "solver: {max_iters: 1}"; cat "$work/ok.yaml"; } > "$work/unc.yaml"
expect 2 "unconverged: build" "multigrid reached relative residual" -- "$cgrid" build "$work/unc.yaml"
expect 2 "unconverged: deform" "multigrid reached relative residual" -- \
  "$cgrid" deform "$work/unc.yaml" --dv "$work/small.dv" -o "$work/o_unc"
expect 2 "unconverged: jacobian" "multigrid reached relative residual" -- \
  "$cgrid" jacobian "$work/unc.yaml" -o "$work/o_unc/j.npy"
no_output "$work/o_unc" "unconverged deform"
expect 0 "--allow-unconverged" "cgrid: warning: multigrid stopped at relative residual" -- \
  "$cgrid" deform "$work/unc.yaml" --dv "$work/small.dv" -o "$work/o_allow" --allow-unconverged
{ echo "$head_geom"; grid "[21, 11]" "$ok_faces"; printf 'design_variables:\n  - {name: t, link: [box.jmin.0, box.jmin.9]}\n'; } > "$work/link.yaml"
expect 2 "unknown linked variable" "design variable 't' links to 'box.jmin.9', which is no design point" -- "$cgrid" check "$work/link.yaml"
{ echo "$head_geom"; printf 'control_grids:\n  - name: box\n    dims: [5, 5]\n    box: {lo: [5, 5], hi: [6, 6]}\n    faces:\n      jmin: %s\nassociations:\n  - {grid: box, geometry: airfoil}\n' "$ok_faces"; } > "$work/outside.yaml"
expect 2 "geometry outside" "geometry 'airfoil' has no point inside control grid 'box' (21 points, all outside)" -- "$cgrid" check "$work/outside.yaml"
printf 'geometries:\n  - {name: s, file: ok.pts}\nffd:\n  - {name: f, control_points: [2, 2, 2], origin: [0, 0, 0], length: [1, 0, 1]}\n' > "$work/ffd0.yaml"
expect 2 "zero-length FFD box" "ffd0.yaml:4: ffd[0]: FFD 'f': origin and box lengths must be finite, lengths > 0 (axis 1: 0)" -- "$cgrid" check "$work/ffd0.yaml"

# non-finite coordinates name the data file and its line, not the case
printf 'NDIME= 2\nNELEM= 0\nNPOIN= 2\n0 0\nnan 1\nNMARK= 0\n' > "$work/nan.su2"
printf 'geometries:\n  - {name: m, file: nan.su2}\n' > "$work/nan_su2.yaml"; grid "[21, 11]" "$ok_faces" >> "$work/nan_su2.yaml"
expect 2 "NaN in SU2" "nan.su2:5: point 1: coordinate 1 is not a finite number" -- "$cgrid" check "$work/nan_su2.yaml"
printf '0 0\n1 inf\n' > "$work/nan.pts"
sed 's/nan.su2/nan.pts/' "$work/nan_su2.yaml" > "$work/nan_pts.yaml"
expect 2 "inf in points" "nan.pts:2: column 2 is not a finite number" -- "$cgrid" check "$work/nan_pts.yaml"
printf '2 2\n0 1\n0 1\n0 0\n1 nan\n' > "$work/nan.x"
printf 'geometries:\n  - {name: a, naca: "0012", points: 21}\ncontrol_grids:\n  - {name: g, file: nan.x}\n' > "$work/nan_p3d.yaml"
expect 2 "NaN in a Plot3D grid" "nan.x:5: expected a finite number, got 'nan'" -- "$cgrid" check "$work/nan_p3d.yaml"
# a folded cell: the grid's file, the cell, where it is
printf '3 3\n0 1 2 0 3 2 0 1 2\n0 0 0 1 1 1 2 2 2\n' > "$work/fold.x"
sed 's/nan.x/fold.x/' "$work/nan_p3d.yaml" > "$work/fold.yaml"
expect 2 "folded cell" "fold.yaml:4: control_grids[0].file: $work/fold.x: control grid 'g': cell 1 (1,0,0) at (2, 0.5, 0) is folded" -- "$cgrid" check "$work/fold.yaml"

rm -rf "$work"
[ "$fails" = 0 ] && echo "all limits checks passed" || echo "$fails failed"
[ "$fails" = 0 ]
