#!/bin/sh
# Rows (docs/rows.md): `cgrid demo rotor37` builds the 36-blade row with
# one table solve, every blade point inside its grid and every blade the
# first one turned (displacements agree to 1e-12 of the largest); the case
# file it writes is examples/rotor37.yaml and builds; bad `copies:` input is
# exit 2 naming file, line and key.
set -u
cgrid="$1"; src=$(cd "$2" && pwd); data=$(cd "$3" && pwd)
work=$(mktemp -d /tmp/cgrid-cli-rows-XXXXXX)
export CGRID_DEVICE=ref CGRID_DATA_DIR="$data" CGRID_TABLE_CACHE=0
unset CGRID_DEBUG
. "$(dirname "$0")/cli_lib.sh" # fail, run
has() { grep -qF -- "$1" "$work/$3" || { fail "$2: output lacks '$1'"; cat "$work/$3"; }; }

# 1. the demo and its JSON summary (tolerance: 1e-12 of the largest displacement)
run 0 "demo rotor37" -- "$cgrid" demo rotor37 -o "$work/r37"
python3 - "$work/r37/rotor37.json" <<'PY' || fail "rotor37.json does not hold the row's numbers"
import json, sys
s = json.load(open(sys.argv[1]))
bad = []
if s["blades"] != 36: bad.append("blades %r, expected 36" % s["blades"])
if s["table_solves"] != 1: bad.append("table_solves %r, expected 1" % s["table_solves"])
if s["tables_shared"] != 35: bad.append("tables_shared %r, expected 35" % s["tables_shared"])
if not s["max_blade_difference"] < 1e-12: bad.append("max_blade_difference %r >= 1e-12" % s["max_blade_difference"])
if not s["max_displacement_cm"] > 0: bad.append("nothing moved")
if s["all_inside"] is not True or s["points_outside"] != 0: bad.append("points outside: %r" % s["points_outside"])
if s["design_variables"] != 24: bad.append("design_variables %r, expected 24" % s["design_variables"])
for b in bad: print("rotor37.json:", b)
sys.exit(1 if bad else 0)
PY
for f in rotor37_row.vtk rotor37_grid0.vtk rotor37.yaml rotor37_blade.dat rotor37_grid.x; do
  [ -s "$work/r37/$f" ] || fail "demo did not write $f"
done
# the pictures: PNG files (signature) of a readable width
for f in rotor37_row.png rotor37_blade.png; do
  python3 - "$work/r37/$f" <<'PY' || fail "demo did not write the picture $f"
import struct, sys
b = open(sys.argv[1], "rb").read(24)
assert b[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
w, h = struct.unpack(">II", b[16:24])
assert w >= 1200 and h >= 600, (w, h)
PY
done
# 2. its case file is the example, and builds as one row
cmp -s "$work/r37/rotor37.yaml" "$src/examples/rotor37.yaml" ||
  fail "demo's rotor37.yaml differs from examples/rotor37.yaml"
run 0 "check rotor37.yaml" -- "$cgrid" check "$work/r37/rotor37.yaml"
has "36 control grid(s), 36 geometries, 24 design variables" "check rotor37" out
has "geometry blade@35: 2574 inside, 0 on a face, 0 outside" "check rotor37" out
# one table a row: reported and counted once (33x9x17 nodes, 24 points, 3 doubles)
has "row passage@0: 36 grids (35 copies), one shared table of 2908224 bytes" "check rotor37" out
has "grid passage@35: 33x9x17 nodes, 24 design points, table shared with passage@0" "check rotor37" out
has "tables: 2908224 bytes in all" "check rotor37" out
# 3. bad copies: input
cp "$work/r37/rotor37_blade.dat" "$work/r37/rotor37_grid.x" "$work/"
# deformed: every copy's file in the format of copy @0's (its source file's:
# no name line here), copy k's points copy @0's turned by k 120 degrees
sed 's/count: 36/count: 3/' "$src/examples/rotor37.yaml" > "$work/three.yaml"
awk 'BEGIN { for (i = 0; i < 24; i++) print 0.01 * (i % 5) }' > "$work/three.dv"
run 0 "deform three copies" -- "$cgrid" deform "$work/three.yaml" --dv "$work/three.dv" -o "$work/d3"
python3 - "$work/d3" <<'PY' || fail "the copies' files differ in format or points"
import math, sys
d = sys.argv[1]
rows = [open("%s/blade@%d.dat" % (d, k)).read().splitlines() for k in range(3)]
bad = []
for k, r in enumerate(rows):
    if len(r) != len(rows[0]): bad.append("blade@%d.dat: %d lines, blade@0.dat %d" % (k, len(r), len(rows[0])))
    if any(len(l.split()) != 3 for l in r): bad.append("blade@%d.dat: a line that is not 3 numbers: %r" % (k, r[0]))
p0 = [[float(v) for v in l.split()] for l in rows[0]]
for k in (1, 2):
    c, s = math.cos(2 * math.pi * k / 3), math.sin(2 * math.pi * k / 3)
    for l, (x, y, z) in zip(rows[k], p0):
        q = [float(v) for v in l.split()] if len(l.split()) == 3 else [math.nan] * 3
        e = max(abs(q[0] - (c * x - s * y)), abs(q[1] - (s * x + c * y)), abs(q[2] - z))
        if not e < 1e-9:
            bad.append("blade@%d.dat: %r is not blade@0's (%g %g %g) turned" % (k, l, x, y, z)); break
for b in bad: print(b)
sys.exit(1 if bad else 0)
PY
sed 's/count: 36/count: 1/' "$src/examples/rotor37.yaml" > "$work/one.yaml"
run 2 "copies count 1" -- "$cgrid" check "$work/one.yaml"
has "one.yaml:14: control_grids[0].copies.count" "count names its key" err
sed 's/count: 36,/count: 3, angles: [5, 10, 20],/' "$src/examples/rotor37.yaml" > "$work/ang.yaml"
run 2 "copies angles" -- "$cgrid" check "$work/ang.yaml"
has "first is 0" "angles message" err
sed 's/geometries: \[blade\]/geometries: [wing]/' "$src/examples/rotor37.yaml" > "$work/geo.yaml"
run 2 "copies unknown geometry" -- "$cgrid" check "$work/geo.yaml"
has "copies.geometries[0]" "geometry names its key" err
# 4. all files or none: a file-size limit (EFBIG: SIGXFSZ ignored) fails the
# first file; nothing appears, no temporaries stay
( trap '' XFSZ; ulimit -f 64; exec "$cgrid" demo rotor37 -o "$work/small" ) \
  >"$work/out" 2>"$work/err"; rc=$?
[ "$rc" = 1 ] || { fail "demo rotor37 under a file-size limit: exit $rc, expected 1"; cat "$work/err"; }
has "cannot write $work/small/rotor37_blade.dat: File too large" "the failed file and why" err
left=$(ls -A "$work/small" 2>/dev/null)
[ -z "$left" ] || fail "demo rotor37 left files behind: $left"
rm -rf "$work"
[ "$fails" = 0 ] || { echo "$fails failure(s)"; exit 1; }
