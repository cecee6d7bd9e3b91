#!/bin/sh
# The cgrid command's errors for everyday mistakes: each names where the bad
# value came from (a case file's line and key, --device, CGRID_DEVICE, an
# option), is found before any long work, and a failed command prints no
# success summary. Exit 2 for bad input, 1 for a failure of the machine.
set -u
cgrid="$1"; src=$(cd "$2" && pwd); data=$(cd "$3" && pwd)
work=$(mktemp -d /tmp/cgrid-cli-errors-XXXXXX)
export CGRID_DEVICE=ref
unset CGRID_DEBUG
. "$(dirname "$0")/cli_lib.sh" # fail, run
has() { # has TEXT DESCRIPTION [out|err]
  grep -qF -- "$1" "$work/${3:-err}" || { fail "$2: ${3:-err} lacks '$1'"; cat "$work/${3:-err}"; }
}
lacks() {
  ! grep -qF -- "$1" "$work/${3:-err}" || { fail "$2: ${3:-err} has '$1'"; cat "$work/${3:-err}"; }
}
# a small 2-D case: an airfoil file in a 21x11 grid, 8 + 8 design variables
cp "$data/naca0012.dat" "$work/foil.dat"
cat > "$work/foil.yaml" <<'Y'
geometries:
  - {name: foil, file: foil.dat}
control_grids:
  - name: box
    dims: [21, 11]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
    faces:
      imin: fixed
      imax: fixed
      jmin: {type: design, even: 8, direction: [0, 1]}
      jmax: {type: design, even: 8, direction: [0, 1]}
Y
awk 'BEGIN { for (k = 0; k < 16; k++) print 0.001 }' > "$work/ok.dv"
case="$work/foil.yaml"

# 1. an unknown device: blamed on the case file's key, --device or CGRID_DEVICE
{ printf 'solver: {rtol: 1.0e-10}\ndevice: nosuch\n'; cat "$case"; } > "$work/dev.yaml"
run 2 "device key" -- "$cgrid" check "$work/dev.yaml"
has "$work/dev.yaml:2: device: unknown device 'nosuch'; available:" "device key"
lacks "from device option" "device key"
run 2 "--device" -- "$cgrid" check "$case" --device nosuch
has "cgrid check: --device: unknown device 'nosuch'; available:" "--device"
lacks "foil.yaml" "--device blames the case file"
run 2 "--device over the key" -- "$cgrid" check "$work/dev.yaml" --device nosuch2
has "cgrid check: --device: unknown device 'nosuch2'" "--device over the key"
run 2 "CGRID_DEVICE" -- env CGRID_DEVICE=nosuch "$cgrid" check "$case"
has "CGRID_DEVICE: unknown device 'nosuch'; available:" "CGRID_DEVICE"
lacks "foil.yaml" "CGRID_DEVICE blames the case file"
run 2 "demo --device" -- "$cgrid" demo -o "$work/d" --device nosuch
has "cgrid demo: --device: unknown device 'nosuch'" "demo --device"

# 2-3. deform: the design vector is read and checked before the tables are
# built; a failure prints no summary
for bad in missing length names numbers; do
  dv="$work/$bad.dv"
  case $bad in
  missing) dv="$work/nothere.dv" ;;
  length) head -n 5 "$work/ok.dv" > "$dv" ;;
  names) printf 'box.jmin.0 0.1\nnosuch.var 0.2\n' > "$dv" ;;
  numbers) sed '3s/.*/zero/' "$work/ok.dv" > "$dv" ;;
  esac
  run 2 "deform --dv $bad" -- "$cgrid" deform "$case" --dv "$dv" -o "$work/o-$bad"
  [ $bad = missing ] && has "nothere.dv" "deform --dv missing names the file"
  lacks "table" "deform --dv $bad built the tables first"
  lacks "deformed " "deform --dv $bad: a summary" out
done
run 0 "deform" -- "$cgrid" deform "$case" --dv "$work/ok.dv" -o "$work/o-ok"
has "deformed $case with $work/ok.dv: 16 design variables" "deform summary" out
[ "$(tail -n 1 "$work/out" | cut -c1-9)" = "deformed " ] || fail "deform: the summary is not the last line"
# inverted elements (20 times the SU2 example's vector): exit 2, no summary
awk '/^#/ { next } NF == 2 { printf "%s %.17g\n", $1, $2 * 20 }' "$src/examples/su2_naca0012.dv" > "$work/big.dv"
run 2 "deform inverting" -- "$cgrid" deform "$src/examples/su2_naca0012.yaml" --dv "$work/big.dv" -o "$work/o-big"
has "invert" "deform inverting"
lacks "deformed " "deform inverting: a summary" out
# a read-only output folder (as a user that may not write there): exit 1, no summary
if command -v setpriv >/dev/null && [ "$(id -u)" = 0 ]; then
  chmod 755 "$work"; mkdir -p "$work/ro" "$work/cache"; chmod 777 "$work/cache"
  nobody() { setpriv --reuid=nobody --regid=nogroup --clear-groups env XDG_CACHE_HOME="$work/cache" "$@"; }
  run 1 "deform into a read-only folder" -- nobody "$cgrid" deform "$case" --dv "$work/ok.dv" -o "$work/ro"
  lacks "deformed " "deform into a read-only folder: a summary" out
  # 5. write errors name the target, not its temporary, and the OS reason
  has "cannot write '$work/ro/foil.dat': Permission denied" "deform into a read-only folder"
  lacks ".cgrid-tmp" "deform into a read-only folder names a temporary"
  run 1 "plot into a read-only folder" -- nobody "$cgrid" plot "$case" -o "$work/ro/x.png"
  has "cgrid plot: cannot write $work/ro/x.png: Permission denied" "plot into a read-only folder"
  lacks ".cgrid-tmp" "plot into a read-only folder names a temporary"
  run 1 "demo into a read-only folder" -- nobody "$cgrid" demo fig6 -o "$work/ro"
  has "Permission denied" "demo into a read-only folder"
  lacks ".cgrid-tmp" "demo into a read-only folder names a temporary"
fi
# a full disk (a 64 KiB tmpfs, where this user may mount one): the reason
full="$work/full"; mkdir -p "$full"
if mount -t tmpfs -o size=64k tmpfs "$full" 2>/dev/null; then
  trap 'umount "$full" 2>/dev/null' EXIT
  for d in wing naca0012; do
    run 1 "demo $d on a full disk" -- "$cgrid" demo $d -o "$full"
    has "No space left on device" "demo $d on a full disk"
    rm -rf "$full"/*
  done
  run 1 "demo into a new folder on a full disk" -- "$cgrid" demo wing -o "$full/a/b"
  [ -e "$full/a" ] && fail "a failed demo left the empty folders it made"
  umount "$full"; trap - EXIT
fi
run 2 "deform -o a file" -- "$cgrid" deform "$case" --dv "$work/ok.dv" -o "$case"
has "cgrid deform: -o $case: not a folder" "deform -o a file"

# 4. jacobian: an unknown extension is refused before any work, not
# written as NumPy binary; --format still names any file
for o in J.txt J.dv J; do
  run 2 "jacobian -o $o" -- "$cgrid" jacobian "$case" -o "$work/$o"
  has "expected a name ending in .npy, .csv or .coo (or --format npy, csv or sparse)" "jacobian -o $o"
  [ -e "$work/$o" ] && fail "jacobian -o $o wrote the file"
done
run 2 "jacobian -o new/sub/J.txt" -- "$cgrid" jacobian "$case" -o "$work/new/sub/J.txt"
[ -e "$work/new" ] && fail "a refused jacobian left the folders it made"
run 2 "jacobian --format" -- "$cgrid" jacobian "$case" -o "$work/J.npy" --format npz
has "cgrid jacobian: --format: expected npy, csv or sparse, got 'npz'" "jacobian --format"
run 0 "jacobian --format csv -o J.txt" -- "$cgrid" jacobian "$case" -o "$work/J.txt" --format csv
head -c 17 "$work/J.txt" | grep -q "^row,point,compon" || fail "jacobian --format csv: not a CSV file"

# 6. a folder as the case file
run 2 "a folder as the case" -- "$cgrid" check "$work"
has "$work: is a directory, expected a case file (.yaml)" "a folder as the case"
lacks "YAML syntax error" "a folder as the case"

# 7. a design face without stations: at its line, with the way out
sed 's/jmax: {type: design, even: 8, direction: \[0, 1\]}/jmax: design/' "$case" > "$work/nost.yaml"
sed 's/jmax: {type: design, even: 8, direction: \[0, 1\]}/jmax: {type: design, direction: [0, 1]}/' "$case" > "$work/nost2.yaml"
for y in nost nost2; do
  run 2 "design face without stations ($y)" -- "$cgrid" check "$work/$y.yaml"
  has "$work/$y.yaml:11: control_grids[0].faces.jmax: a design face needs design points: add 'even: N' or 'stations: [...]'" "$y"
done

# 10. copies: wrong lengths, one place twice, the renamed original, a copy
# that carries nothing
awk 'BEGIN { for (i = 0; i < 40; i++) { a = 6.283185307179586 * i / 40
             printf "%.17g %.17g\n", 1.25 + 0.3 * cos(a), 0.05 * sin(a) } }' > "$work/vane.dat"
copies() { # copies COPIES [EXTRA]: a 2-D grid with copies, line 12 the copies
  cat <<Y
geometries:
  - {name: vane, file: vane.dat}
control_grids:
  - name: cell
    dims: [11, 7]
    box: {lo: [0.5, -0.3], hi: [2.0, 0.3]}
    faces:
      imin: fixed
      imax: fixed
      jmin: {type: design, even: 3, direction: [0, 1]}
      jmax: {type: design, even: 3, direction: [0, 1]}
    copies: $1
${2:-}
Y
}
copies "{count: 4, geometries: [vane]}" > "$work/cp.yaml"
run 0 "copies" -- "$cgrid" check "$work/cp.yaml"
has "; 0 warning(s)" "copies with a geometry warn" out
copies "{count: 4, angles: [0, 90, 180], geometries: [vane]}" > "$work/cp.yaml"
run 2 "copies: 3 angles of 4" -- "$cgrid" check "$work/cp.yaml"
has "cp.yaml:12: control_grids[0].copies.angles: expected a list of 4 numbers, got 3 numbers" "3 angles"
copies "{count: 4, origin: [0, 0, 0], geometries: [vane]}" > "$work/cp.yaml"
run 2 "copies: a 3-D origin in 2-D" -- "$cgrid" check "$work/cp.yaml"
has "copies.origin: expected a list of 2 numbers, got 3 numbers" "origin"
copies "{count: 4, angles: [0, 0, 180, 270], geometries: [vane]}" > "$work/cp.yaml"
run 2 "copies: two at one angle" -- "$cgrid" check "$work/cp.yaml"
has "copies.angles: expected angles apart modulo 360, got 0 for copies @0 and @1" "same angle"
copies "{count: 4, angles: [0, 90, 180, 360], geometries: [vane]}" > "$work/cp.yaml"
run 2 "copies: 360 is 0" -- "$cgrid" check "$work/cp.yaml"
has "got 360 for copies @0 and @3" "360 is 0"
copies "{count: 4, geometries: [vane]}" "associations:
  - {grid: cell@1, geometry: vane}" > "$work/cp.yaml"
run 2 "copies: the original's name" -- "$cgrid" check "$work/cp.yaml"
has "got 'vane', which the copies of grid 'cell' renamed vane@0..vane@3" "renamed"
copies "{count: 4}" > "$work/cp.yaml"
run 0 "copies without geometries" -- "$cgrid" check "$work/cp.yaml"
has "warning: copy 'cell@1' carries no geometry, so it moves nothing" "a copy carries nothing" out
lacks "; 0 warning(s)" "a copy carries nothing" out

# 8. the command line: a missing value, an extra argument, an option twice
run 2 "--dv without a value" -- "$cgrid" check "$case" --dv
has "cgrid check: --dv: missing value (a design-vector file)" "--dv without a value"
run 2 "--dv before another option" -- "$cgrid" check "$case" --dv --device ref
has "cgrid check: --dv: missing value" "--dv before another option"
run 2 "demo -o without a value" -- "$cgrid" demo -o
has "cgrid demo: -o: missing value" "demo -o without a value"
lacks "unknown option" "demo -o without a value"
run 2 "two demos" -- "$cgrid" demo wing fig6 -o "$work/two"
has "cgrid demo: one demo at a time: got 'wing' and 'fig6'" "two demos"
[ -e "$work/two" ] && fail "two demos: ran one"
run 2 "--dv twice" -- "$cgrid" check "$case" --dv "$work/ok.dv" --dv="$work/ok.dv"
has "cgrid check: --dv given twice" "--dv twice"
run 2 "-o and --output" -- "$cgrid" deform "$case" --dv "$work/ok.dv" -o "$work/a" --output "$work/b"
has "cgrid deform: --output given twice" "-o and --output"
run 2 "--max-nodes twice" -- "$cgrid" check "$case" --max-nodes 5000 --max-nodes=6000
has "--max-nodes given twice" "--max-nodes twice"
# apart (other arguments between the copies, before or after the case): the same error
run 2 "--max-nodes twice, apart" -- "$cgrid" check --max-nodes 5000 "$case" --max-nodes 6000
has "cgrid check: --max-nodes given twice ('--max-nodes' and '--max-nodes'): give it once" \
  "--max-nodes twice, apart"
run 2 "--max-points twice, apart" -- "$cgrid" check --max-points=5000 "$case" --dv "$work/ok.dv" \
  --max-points 6000
has "cgrid check: --max-points given twice ('--max-points=5000' and '--max-points'): give it once" \
  "--max-points twice, apart"
run 0 "--max-nodes and --max-points apart" -- "$cgrid" check --max-nodes 100000 "$case" \
  --max-points 100000
run 0 "a negative number as a value" -- "$cgrid" plot "$case" --azimuth -30 -o "$work/p.png"

# 9. the top-level help: check's --dv, and what a bare cgrid does
run 0 "help" -- "$cgrid" --help
has "check CASE [--dv FILE]" "help lists check --dv" out
has "no command: the default demo, naca0012, into ./demo-out" "help says what a bare cgrid does" out

rm -rf "$work"
[ $fails = 0 ] && echo "cli_errors_test: ok" || echo "cli_errors_test: $fails failure(s)"
[ $fails = 0 ]
