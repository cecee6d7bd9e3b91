#!/bin/sh
# Output safety of the cgrid command (docs/output-safety.md): an output that
# is an input is refused (exit 2) and the inputs stay byte-identical; a
# command's files appear all together or not at all, also when it is killed;
# a full disk exits 1 and leaves the old files; concurrent runs do not
# collide. Usage: cli_output_safety_test.sh CGRID SRC DATA [MODE], MODE one of
# clash (default), diskfull, kill, concurrent. Exit 0 pass, 77 skipped.
set -u
cgrid="$1"; src=$(cd "$2" && pwd); data=$(cd "$3" && pwd); mode="${4:-clash}"
: "$src"
export CGRID_DEVICE=ref
# kill and concurrent move ~100 MB: on a tmpfs where there is one (fsync is
# then free; a SIGKILL does not care)
base=/tmp; [ "$mode" = kill ] || [ "$mode" = concurrent ] && [ -d /dev/shm ] && [ -w /dev/shm ] && base=/dev/shm
work=$(mktemp -d "$base/cgrid-outsafe-XXXXXX")
export XDG_CACHE_HOME="$work/cache"
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
finish() {
  [ "$fails" = 0 ] && echo "cli_output_safety_test $mode: all checks passed"
  [ -n "${full:-}" ] && umount "$full"
  rm -rf "$work"
  exit "$fails"
}
expect() { # expect RC DESCRIPTION NEEDLE -- command...
  want="$1"; what="$2"; needle="$3"; shift 4
  "$@" >"$work/out" 2>"$work/err"; rc=$?
  if [ "$rc" != "$want" ]; then
    fail "$what: exit $rc, expected $want"; cat "$work/out" "$work/err"; return
  fi
  if [ -n "$needle" ] && ! grep -qF -- "$needle" "$work/out" "$work/err"; then
    fail "$what: output lacks '$needle'"; cat "$work/out" "$work/err"
  fi
}
no_temps() { # no_temps DIR WHAT: no temporary of an output set is left
  left=$(ls -A "$1" 2>/dev/null | grep '^\.cgrid-tmp\.' || true)
  [ -z "$left" ] || fail "$2: temporaries left in $1: $left"
}

# The input folder: a geometry, a Plot3D control grid, a DV file, a seed, a
# target, a PyGeM .prm and its points. Copies in orig/ to compare against.
in="$work/in"; mkdir -p "$in/sub" "$work/orig"
cp "$data/rae2822.dat" "$in/rae.dat"
awk 'BEGIN { ni = 9; nj = 7; print ni, nj
  for (j = 0; j < nj; j++) for (i = 0; i < ni; i++) printf "%.6f\n", -0.1 + 1.2 * i / (ni - 1)
  for (j = 0; j < nj; j++) for (i = 0; i < ni; i++) printf "%.6f\n", -0.2 + 0.4 * j / (nj - 1) }' > "$in/grid.x"
printf '0.01\n0.02\n' > "$in/up.dv"
awk 'NR > 1 { print "0.5 1.0" }' "$in/rae.dat" > "$in/seed.txt"
cp "$in/rae.dat" "$in/tgt.dat"
cp "$data/parameters_test_ffd_sphere.prm" "$in/f.prm"
cp "$data/meshpoints_sphere_orig.npy" "$in/p.npy"
write_case() { # write_case [DECOY-GEOMETRY-LINE]: the case file, optionally a second geometry
  { echo "geometries:"; echo "  - {name: rae, file: rae.dat}"; [ -n "${1:-}" ] && echo "  - $1"
    cat <<'Y'
control_grids:
  - name: box
    file: grid.x
    faces: {jmax: {type: design, even: 2, direction: [0, 1]}}
Y
  } > "$in/case.yaml"
}
write_case
snapshot() { rm -rf "$work/orig"; cp -a "$in" "$work/orig"; }
unchanged() { # unchanged WHAT: every input byte-identical to the snapshot
  for f in $(cd "$work/orig" && find . -type f); do
    cmp -s "$work/orig/$f" "$in/$f" || fail "$1: input $f was changed"
  done
}

if [ "$mode" = clash ]; then
  snapshot
  expect 0 "deform into a new folder" "wrote $work/o/rae.dat" -- \
    "$cgrid" deform "$in/case.yaml" --dv "$in/up.dv" -o "$work/o"
  # deform and fit: each output name in turn made to fall on each input by
  # a second geometry named after it (its own file in sub/)
  for t in rae.dat grid.x up.dv case.yaml tgt.dat; do
    b=${t%.*}
    case "$t" in
      rae.dat) write_case ;;
      grid.x) cp "$in/grid.x" "$in/sub/grid.x"; write_case "{name: grid, file: sub/grid.x}" ;;
      *) cp "$in/rae.dat" "$in/sub/$t"; write_case "{name: $b, file: sub/$t}" ;;
    esac
    snapshot
    if [ "$t" != tgt.dat ]; then # deform's inputs: case, geometry, grid, DV file
      expect 2 "deform output on $t" "is the input file" -- \
        "$cgrid" deform "$in/case.yaml" --dv "$in/up.dv" -o "$in"
      unchanged "deform output on $t"
    fi
    if [ "$t" != up.dv ]; then # fit's: case, geometry, grid, target
      expect 2 "fit output on $t" "is the input file" -- \
        "$cgrid" fit "$in/case.yaml" --target "rae=$in/tgt.dat" -o "$in"
      unchanged "fit output on $t"
    fi
    no_temps "$in" "refused runs"
  done
  write_case; rm -rf "$in/sub"; mkdir "$in/sub"; snapshot
  # the DV file inside the output folder, under an output's name
  mkdir -p "$work/o2"; printf '0.01\n0.02\n' > "$work/o2/rae.dat"; cp "$work/o2/rae.dat" "$work/o2.keep"
  expect 2 "deform --dv among the outputs" "is the input file '$work/o2/rae.dat'" -- \
    "$cgrid" deform "$in/case.yaml" --dv "$work/o2/rae.dat" -o "$work/o2"
  cmp -s "$work/o2/rae.dat" "$work/o2.keep" || fail "deform replaced its DV file"
  [ ! -e "$work/o2/rae.vtk" ] || fail "a refused deform wrote other files"
  expect 2 "deform -o a file" "-o $in/case.yaml: not a folder" -- "$cgrid" deform "$in/case.yaml" --dv "$in/up.dv" -o "$in/case.yaml"
  # one file under other names: a hard link, a symbolic link, other spellings
  ln "$in/rae.dat" "$work/hard.dat"; ln -s "$in/grid.x" "$work/soft.x"
  for o in "$in/case.yaml" "$in/rae.dat" "$in/grid.x" "$work/hard.dat" "$work/soft.x" \
           "$in/./rae.dat" "$in/sub/../case.yaml"; do
    expect 2 "jacobian -o $o" "is the input file" -- "$cgrid" jacobian "$in/case.yaml" -o "$o"
    expect 2 "vjp -o $o" "is the input file" -- "$cgrid" vjp "$in/case.yaml" --seed "$in/seed.txt" -o "$o"
  done
  expect 2 "vjp -o its seed" "is the input file" -- "$cgrid" vjp "$in/case.yaml" --seed "$in/seed.txt" -o "$in/seed.txt"
  expect 2 "jacobian -o new/../input" "is the input file" -- "$cgrid" jacobian "$in/case.yaml" -o "$in/new/../rae.dat"
  unchanged "jacobian and vjp"
  mkdir -p "$work/tg"; cp "$in/tgt.dat" "$work/tg/fit.dv"; cp "$work/tg/fit.dv" "$work/tg.keep"
  expect 2 "fit: fit.dv on its target" "is the input file" -- \
    "$cgrid" fit "$in/case.yaml" --target "rae=$work/tg/fit.dv" -o "$work/tg"
  cmp -s "$work/tg/fit.dv" "$work/tg.keep" || fail "fit replaced its target"
  expect 2 "ffd -o its points" "is the input file" -- "$cgrid" ffd "$in/f.prm" "$in/p.npy" -o "$in/p.npy"
  expect 2 "ffd -o its .prm" "is the input file" -- "$cgrid" ffd "$in/f.prm" "$in/p.npy" -o "$in/f.prm"
  unchanged "ffd"
  no_temps "$in" "refused runs"
  # the outputs themselves: all of them, and --in-place replaces on purpose
  expect 0 "ffd" "written to" -- "$cgrid" ffd "$in/f.prm" "$in/p.npy" -o "$work/p2.npy"
  expect 0 "jacobian csv" "written to" -- "$cgrid" jacobian "$in/case.yaml" -o "$work/j.csv"
  expect 0 "vjp" "written to" -- "$cgrid" vjp "$in/case.yaml" --seed "$in/seed.txt" -o "$work/g.dv"
  expect 0 "fit" "wrote" -- "$cgrid" fit "$in/case.yaml" --target "rae=$in/tgt.dat" -o "$work/fit"
  [ -s "$work/fit/fit.dv" ] && [ -s "$work/fit/rae.dat" ] || fail "fit outputs missing"
  # (fontconfig under cairo keeps a few caches to exit: no leak check here)
  expect 0 "demo" "wrote" -- env ASAN_OPTIONS=detect_leaks=0 "$cgrid" demo -o "$work/demo"
  [ -s "$work/demo/naca0012.png" ] || fail "demo picture missing"
  no_temps "$work" "finished runs"; no_temps "$work/fit" "fit"; no_temps "$work/demo" "demo"
  cp "$in/p.npy" "$work/p.keep"
  expect 0 "ffd --in-place" "written to" -- "$cgrid" ffd "$in/f.prm" "$in/p.npy" -o "$in/p.npy" --in-place
  cmp -s "$in/p.npy" "$work/p2.npy" || fail "ffd --in-place did not write the deformed points"
  cp "$work/p.keep" "$in/p.npy"
  expect 0 "deform --in-place" "wrote $in/rae.dat" -- \
    "$cgrid" deform "$in/case.yaml" --dv "$in/up.dv" -o "$in" --in-place
  cmp -s "$in/rae.dat" "$work/o/rae.dat" || fail "deform --in-place did not write the deformed geometry"
  cp "$work/orig/rae.dat" "$in/rae.dat"; rm -f "$in/rae.vtk" "$in/grid_box.vtk"

  # build writes the table cache only: an input that sits in the cache folder
  # under an entry's name, or any other name, is neither replaced nor evicted
  CGRID_TABLE_CACHE_DIR="$work/tc" "$cgrid" build "$in/case.yaml" >/dev/null 2>&1
  entry=$(ls "$work/tc" | grep '\.tbl$' | head -1)
  [ -n "$entry" ] || fail "build stored no table"
  cp "$in/rae.dat" "$in/$entry"; cp "$in/rae.dat" "$in/other.tbl"
  sed "s/file: rae.dat/file: $entry/" "$in/case.yaml" > "$in/tcase.yaml"
  sed "s/even: 2/even: 3/" "$in/case.yaml" > "$in/ecase.yaml"
  snapshot
  expect 0 "build: an input named like the cache entry" "is not a cache entry; left alone" -- \
    env CGRID_DEBUG=1 CGRID_TABLE_CACHE_DIR="$in" "$cgrid" build "$in/tcase.yaml"
  expect 0 "build: eviction beside an input" "evicted" -- env CGRID_DEBUG=1 \
    CGRID_TABLE_CACHE_DIR="$in" CGRID_TABLE_CACHE_MAX_MB=0.000001 "$cgrid" build "$in/ecase.yaml"
  unchanged "build"
  finish
fi

if [ "$mode" = diskfull ]; then
  full="$work/full"; mkdir -p "$full"
  if ! mount -t tmpfs -o size=64k tmpfs "$full" 2>/dev/null; then
    echo "cli_output_safety_test diskfull: cannot mount a small tmpfs here: skipped"
    rm -rf "$work"; exit 77
  fi
  # the old set fits; the new one (a finer geometry of the same name) does not
  expect 0 "deform onto the small disk" "wrote $full/rae.dat" -- \
    "$cgrid" deform "$in/case.yaml" --dv "$in/up.dv" -o "$full"
  mkdir -p "$work/keep"; cp "$full"/* "$work/keep/"
  awk 'BEGIN { for (i = 0; i < 3000; i++) printf "%.17g %.17g\n", 0.05 + 0.9 * i / 2999, 0.1 * sin(i) }' > "$in/fine.dat"
  sed 's/file: rae.dat/file: fine.dat/' "$in/case.yaml" > "$in/fine.yaml"
  expect 1 "deform: disk full exits 1" "No space left on device" -- \
    "$cgrid" deform "$in/fine.yaml" --dv "$in/up.dv" -o "$full"
  for f in rae.dat rae.vtk grid_box.vtk; do
    cmp -s "$work/keep/$f" "$full/$f" || fail "disk full: old $f lost or changed"
  done
  expect 1 "jacobian: disk full exits 1" "No space left on device" -- \
    "$cgrid" jacobian "$in/fine.yaml" -o "$full/j.csv"
  expect 1 "vjp: disk full exits 1" "" -- sh -c "dd if=/dev/zero of='$full/pad' bs=1k count=64 2>/dev/null; \
    '$cgrid' vjp '$in/case.yaml' --seed '$in/seed.txt' -o '$full/g.dv'"
  rm -f "$full/pad"
  [ ! -e "$full/j.csv" ] && [ ! -e "$full/g.dv" ] || fail "disk full: a partial output appeared"
  no_temps "$full" "disk full"
  finish
fi

if [ "$mode" = concurrent ]; then
  # two cases whose Jacobians differ (2 and 3 columns) over 200,000 points
  awk 'BEGIN { srand(7); for (i = 0; i < 200000; i++) printf "%.17g %.17g\n", 0.05 + 0.9 * rand(), -0.15 + 0.3 * rand() }' > "$in/big.dat"
  for k in 2 3; do
    sed -e 's/file: rae.dat/file: big.dat/' -e "s/even: 2/even: $k/" "$in/case.yaml" > "$in/c$k.yaml"
    "$cgrid" jacobian "$in/c$k.yaml" -o "$work/ref$k.csv" >/dev/null 2>&1 || fail "jacobian c$k"
  done
  for round in 1 2 3; do
    "$cgrid" jacobian "$in/c2.yaml" -o "$work/j.csv" >"$work/o2" 2>&1 & p2=$!
    "$cgrid" jacobian "$in/c3.yaml" -o "$work/j.csv" >"$work/o3" 2>&1 & p3=$!
    wait $p2; r2=$?; wait $p3; r3=$?
    [ "$r2" = 0 ] && [ "$r3" = 0 ] || { fail "round $round: exits $r2 and $r3"; cat "$work/o2" "$work/o3"; }
    cmp -s "$work/j.csv" "$work/ref2.csv" || cmp -s "$work/j.csv" "$work/ref3.csv" ||
      fail "round $round: the result is neither run's Jacobian whole"
    no_temps "$work" "round $round"
  done
  finish
fi

if [ "$mode" = kill ]; then
  # four geometries of 240,000 points: each deform writes ~100 MB (point
  # columns and VTK). A SIGKILL at a random moment of each run; afterwards
  # every file must be whole and belong to the old or the new set: both the
  # same set, or the rename window (files renamed so far new, in the order
  # of the listing, the others old with their temporaries still there).
  npts=${CGRID_KILL_POINTS:-240000}; limit=${CGRID_KILL_SECONDS:-120}; kills=${CGRID_KILLS:-20}
  { echo "geometries:"
    for g in 1 2 3 4; do
      awk -v n="$npts" -v s="$g" 'BEGIN { srand(s); for (i = 0; i < n; i++) printf "%.17g %.17g\n", 0.05 + 0.9 * rand(), -0.15 + 0.3 * rand() }' > "$in/g$g.dat"
      echo "  - {name: g$g, file: g$g.dat}"
    done
    sed -n '/^control_grids:/,$p' "$in/case.yaml"
  } > "$in/big.yaml"
  # three design vectors; one uninterrupted run each gives every file's checksum
  printf '0.01\n0.02\n' > "$work/A.dv"; printf '0.03\n-0.01\n' > "$work/B.dv"; printf '%s\n' -0.02 0.04 > "$work/C.dv"
  t0=$(date +%s)
  for v in A B C; do
    "$cgrid" deform "$in/big.yaml" --dv "$work/$v.dv" -o "$work/ref$v" > "$work/ref$v.out" 2>&1 || fail "reference run $v"
  done
  t1=$(date +%s); per=$(( (t1 - t0 + 2) / 3 )); [ "$per" -ge 1 ] || per=1
  order=$(sed -n 's|^  wrote .*/||p' "$work/refA.out")
  for v in A B C; do (cd "$work/ref$v" && cksum $order) | awk -v v=$v '{ print $1, $3, v }'; done > "$work/sums"
  echo "reference runs: $per s each, $(du -sm "$work/refA" | cut -f1) MB per set"
  out="$work/kill"; mkdir -p "$out"
  ident() { # ident FILE: A, B or C by checksum, "-" if missing, "?" if none matches
    [ -e "$out/$1" ] || { echo -; return; }
    s=$(cksum < "$out/$1" | cut -d' ' -f1)
    awk -v s="$s" -v f="$1" '$1 == s && $2 == f { print $3; found = 1; exit } END { if (!found) print "?" }' "$work/sums"
  }
  state=""; for f in $order; do state="$state -"; done
  done_kills=0; windows=0; start=$(date +%s)
  while [ "$done_kills" -lt "$kills" ] && [ $(( $(date +%s) - start )) -lt "$limit" ]; do
    new=A; case "$state" in *A*) new=B; case "$state" in *B*) new=C ;; esac ;; esac
    case "$state" in *A*) case "$state" in *B*) case "$state" in *C*)
      "$cgrid" deform "$in/big.yaml" --dv "$work/A.dv" -o "$out" >/dev/null 2>&1
      state=""; for f in $order; do state="$state A"; done; continue ;; esac ;; esac ;; esac
    delay=$(awk -v p="$per" -v s="$(od -An -N4 -tu4 /dev/urandom)" 'BEGIN { srand(s); printf "%.2f", 1.1 * p * rand() }')
    "$cgrid" deform "$in/big.yaml" --dv "$work/$new.dv" -o "$out" >/dev/null 2>&1 &
    pid=$!
    sleep "$delay"; kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
    done_kills=$((done_kills + 1))
    got=""; for f in $order; do got="$got $(ident "$f")"; done
    # classify: every file old or new, new ones a prefix, old ones with a temporary
    verdict=$(echo "$state|$got|$new" | awk -F'|' '{
      n = split($1, o, " "); split($2, g, " "); nw = $3; prefix = 1; mixed = 0; nnew = 0
      for (i = 1; i <= n; i++) {
        if (g[i] == "?") { print "bad " i; exit }
        if (g[i] != o[i] && g[i] != nw) { print "bad " i; exit }
        if (g[i] == nw && o[i] != nw) { if (!prefix) { print "order " i; exit } nnew++ }
        else if (o[i] != nw) prefix = 0
      }
      changed = 0; for (i = 1; i <= n; i++) if (o[i] != nw) changed++
      print (nnew == 0 ? "old" : nnew == changed ? "new" : "window " nnew) }')
    case "$verdict" in
      old|new) ;;
      window*)
        windows=$((windows + 1)); k=${verdict#window }; i=0
        for f in $order; do
          i=$((i + 1)); [ "$i" -gt "$k" ] || continue
          [ -e "$out/.cgrid-tmp.$pid.$f" ] || fail "kill $done_kills: $f not renamed yet, but its temporary is gone"
        done ;;
      *) fail "kill $done_kills (dv $new, after ${delay} s): the folder holds ($got) after ($state): $verdict"
         ls -la "$out" ;;
    esac
    state="$got"
  done
  echo "kills: $done_kills in $(( $(date +%s) - start )) s (limit $limit s), rename windows hit: $windows"
  [ "$done_kills" -ge 3 ] || fail "only $done_kills kills within $limit s"
  ls -A "$out" | grep -q '^\.cgrid-tmp\.' && echo "temporaries of killed runs present before the last run: yes"
  expect 0 "uninterrupted run after the kills" "wrote" -- "$cgrid" deform "$in/big.yaml" --dv "$work/A.dv" -o "$out"
  for f in $order; do [ "$(ident "$f")" = A ] || fail "last run: $f is not the new set's"; done
  no_temps "$out" "after the uninterrupted run"
  finish
fi
echo "unknown mode '$mode'"; exit 2
