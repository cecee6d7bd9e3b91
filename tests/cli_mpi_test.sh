#!/bin/sh
# cgrid under mpirun (docs/mpi.md) against the serial commands:
#  - deform of a 2-D case with its airfoil in blocks over 2 and 3 ranks;
#  - deform of SU2's NACA 0012 mesh split into 3 partition files
#    (tests/split_su2.py) against the unpartitioned mesh;
#  - vjp over 1..4 ranks against the serial vjp, and the same bits twice;
#  - fit over 3 ranks (TSQR) against 1 rank (SVD), recovering the D used;
#  - the table cache of each rank: a hit on all skips the solve, on one does not;
#  - a missing partition file: every rank exits with the error (code 2),
#    under a timeout, never a hang.
# Tolerance: 1e-12 absolute on coordinates and gradients (O(1) values).
# args: cgrid binary, source dir, data dir, mpiexec
set -eu
cgrid="$1"; src="$2"; data="$3"; mpiexec="$4"
command -v python3 >/dev/null || { echo "SKIP: no python3"; exit 77; }
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
mpi() { n=$1; shift; timeout 120 "$mpiexec" --oversubscribe --allow-run-as-root -n "$n" "$@"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
cmp_py="$work/cmp.py"
cat > "$cmp_py" <<'PY'
import ast, struct, sys
def su2(path):
    lines = open(path).read().split('\n')
    for i, l in enumerate(lines):
        if l.startswith('NPOIN='):
            n = int(l.split('=')[1].split()[0])
            return [list(map(float, x.split()[:2])) for x in lines[i + 1:i + 1 + n]]
def npy(path):
    b = open(path, 'rb').read()
    hl = struct.unpack('<H', b[8:10])[0]
    h = ast.literal_eval(b[10:10 + hl].decode())
    rows, cols = h['shape']
    v = struct.unpack('<%dd' % (rows * cols), b[10 + hl:10 + hl + 8 * rows * cols])
    return [list(v[r * cols:(r + 1) * cols]) for r in range(rows)]
def dat(path):
    return [list(map(float, l.split())) for l in open(path).read().split('\n')[1:] if l.strip()]
def dv(path):
    return [[float(l.split()[-1])] for l in open(path) if l.strip() and not l.startswith('#')]
kind, whole, parts = sys.argv[1], sys.argv[2], sys.argv[3:]
read = {'su2': su2, 'npy': npy, 'dat': dat, 'dv': dv}
a = (dat if kind == 'npy' else read[kind])(whole)
b = sum((read[kind](p) for p in parts), [])
if len(a) != len(b): sys.exit('%d rows in %s, %d in the parts' % (len(a), whole, len(b)))
d = max(abs(x - y) for r, s in zip(a, b) for x, y in zip(r, s))
if not d <= 1e-12: sys.exit('largest difference %.3e > 1e-12' % d)
PY

# 1. a block of the airfoil per rank
case2d="$src/tests/mpi/naca2d.yaml"
printf '%s\n' 0.01 0.02 0.03 0.02 0.01 0 -0.01 -0.02 0.01 0.02 0.03 0.02 0.01 0 -0.01 -0.02 > "$work/d.dv"
"$cgrid" deform "$case2d" --dv "$work/d.dv" -o "$work/s" >/dev/null
for n in 2 3; do
  mpi $n "$cgrid" deform "$case2d" --dv "$work/d.dv" -o "$work/b$n" > "$work/out" 2>&1 ||
    { cat "$work/out"; fail "deform over $n ranks"; }
  parts=""; r=0; while [ $r -lt $n ]; do parts="$parts $work/b$n/airfoil.$r.npy"; r=$((r+1)); done
  python3 "$cmp_py" npy "$work/s/airfoil.dat" $parts || fail "blocks over $n ranks"
  [ "$(grep -c 'deformed over' "$work/out")" = 1 ] || fail "rank 0 alone should print: $(cat "$work/out")"
done

# 2. SU2 mesh in 3 partition files
mkdir -p "$work/su2"
python3 "$src/tests/split_su2.py" "$data/mesh_NACA0012_inv.su2" 3 "$work/su2/mesh_%d.su2"
sed "s|file: ../data/mesh_NACA0012_inv.su2|file: $data/mesh_NACA0012_inv.su2|" \
  "$src/examples/su2_naca0012.yaml" > "$work/su2/whole.yaml"
sed "s|    file: ../data/mesh_NACA0012_inv.su2|    partition: {files: mesh_%d.su2}|" \
  "$src/examples/su2_naca0012.yaml" > "$work/su2/part.yaml"
grep -q "partition:" "$work/su2/part.yaml" || fail "partition key not set"
"$cgrid" deform "$work/su2/whole.yaml" --dv "$src/examples/su2_naca0012.dv" -o "$work/su2/s" >/dev/null
mpi 3 "$cgrid" deform "$work/su2/part.yaml" --dv "$src/examples/su2_naca0012.dv" \
  -o "$work/su2/p" > "$work/out" 2>&1 || { cat "$work/out"; fail "partitioned deform"; }
python3 "$cmp_py" su2 "$work/su2/s/mesh.su2" "$work/su2/p/mesh.0.su2" "$work/su2/p/mesh.1.su2" \
  "$work/su2/p/mesh.2.su2" || fail "partitioned SU2 mesh"

# 3. vjp: serial against 1..4 ranks, twice each
python3 -c "
import math
for p in range(201): print(math.cos(0.37 * p), math.sin(0.11 * p))" > "$work/seed.txt"
"$cgrid" vjp "$case2d" --seed "$work/seed.txt" -o "$work/g.dv" >/dev/null
for n in 1 2 3 4; do
  for k in 1 2; do
    mpi $n "$cgrid" vjp "$case2d" --seed "$work/seed.txt" -o "$work/g$n.$k.dv" > "$work/out" 2>&1 ||
      { cat "$work/out"; fail "vjp over $n ranks"; }
  done
  python3 "$cmp_py" dv "$work/g.dv" "$work/g$n.1.dv" || fail "vjp over $n ranks"
  cmp -s "$work/g$n.1.dv" "$work/g$n.2.dv" || fail "vjp over $n ranks differs from run to run"
done

# 4. fit: TSQR over 3 ranks against the one-rank SVD, to the deformed airfoil
tail -n +2 "$work/s/airfoil.dat" > "$work/target.txt"
for n in 1 3; do
  mpi $n "$cgrid" fit "$case2d" --target "airfoil=$work/target.txt" --rcond 0 -o "$work/f$n.dv" \
    > "$work/out" 2>&1 || { cat "$work/out"; fail "fit over $n ranks"; }
done
grep -q "condition" "$work/out" || fail "fit should report the condition: $(cat "$work/out")"
python3 "$cmp_py" dv "$work/f1.dv" "$work/f3.dv" || fail "fit over 3 ranks"
python3 "$cmp_py" dv "$work/d.dv" "$work/f3.dv" || fail "fit over 3 ranks does not recover D"

# 5. the table cache of each rank: a hit on every rank skips the solve and
#    the table's allgather; a hit on one rank only solves on every rank
b0="$work/tc0"; b1="$work/tc1"
for k in 1 2; do
  CGRID_TABLE_CACHE=1 CGRID_TABLE_CACHE_DIR="$b0" mpi 2 "$cgrid" build "$case2d" > "$work/c$k" 2>&1 ||
    { cat "$work/c$k"; fail "build with a cache"; }
done
grep -q "0 hits, 1 misses, 1 written" "$work/c1" || fail "first build: $(cat "$work/c1")"
grep -q "1 hits, 0 misses, 0 written" "$work/c2" || fail "second build: $(cat "$work/c2")"
sent=$(sed -n 's/.* \([0-9]*\) bytes sent.*/\1/p' "$work/c2")
[ "$sent" -lt 1000 ] || fail "a hit on every rank should share no table ($sent bytes sent)"
CGRID_TABLE_CACHE=1 timeout 120 "$mpiexec" --oversubscribe --allow-run-as-root \
  -n 1 env CGRID_TABLE_CACHE_DIR="$b0" "$cgrid" vjp "$case2d" --seed "$work/seed.txt" -o "$work/gc.dv" : \
  -n 1 env CGRID_TABLE_CACHE_DIR="$b1" "$cgrid" vjp "$case2d" --seed "$work/seed.txt" -o "$work/gc.dv" \
  > "$work/out" 2>&1 || { cat "$work/out"; fail "vjp with a hit on one rank"; }
[ -n "$(ls "$b1" 2>/dev/null)" ] || fail "rank 1 should have stored the table it solved"
python3 "$cmp_py" dv "$work/g.dv" "$work/gc.dv" || fail "vjp with a hit on one rank only"

# 6. a missing partition file: every rank stops with the error
rm "$work/su2/mesh_2.su2"
set +e
mpi 3 "$cgrid" deform "$work/su2/part.yaml" --dv "$src/examples/su2_naca0012.dv" \
  -o "$work/su2/q" > "$work/out" 2>&1
rc=$?
set -e
[ $rc = 2 ] || { cat "$work/out"; fail "missing partition file: exit $rc, expected 2"; }
grep -q "mesh_2.su2" "$work/out" || fail "the message should name mesh_2.su2: $(cat "$work/out")"
[ "$(grep -c 'rank 2 of 3 failed' "$work/out")" = 2 ] ||
  fail "ranks 0 and 1 should report rank 2's error: $(cat "$work/out")"
[ ! -e "$work/su2/q" ] || [ -z "$(ls "$work/su2/q")" ] || fail "files written despite the error"
echo "cli mpi test: passed"
