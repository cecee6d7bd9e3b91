#!/bin/sh
# The gallery demos (docs/gallery.md): each demo's JSON summary checked
# against the bounds stated here. Args: cgrid binary, source dir, data dir,
# then which demos: "fast" (default) or "slow" (fig4, fig5: 10 table builds
# of a 201x81 grid with 64 columns each).
set -u
cgrid="$1"; set="${4:-fast}"
work=$(mktemp -d /tmp/cgrid-cli-gallery-XXXXXX)
trap 'rm -rf "$work"' EXIT
export CGRID_DEVICE=ref
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
# demo NAME: runs it into $work/NAME; the PNG and JSON must exist, the PNG
# be a PNG and the printed summary be the file's
demo() {
  "$cgrid" demo "$1" -o "$work/$1" >"$work/$1.out" 2>"$work/$1.err" ||
    { fail "demo $1 exits $?"; cat "$work/$1.err"; return 1; }
  [ -s "$work/$1/$1.json" ] || { fail "demo $1 wrote no $1.json"; return 1; }
  head -c 8 "$work/$1/$1.png" | od -An -tx1 | tr -d ' \n' | grep -q '^89504e470d0a1a0a$' ||
    fail "demo $1: $1.png is not a PNG"
  grep -qF "\"demo\": \"$1\"" "$work/$1.out" || fail "demo $1 does not print its summary"
}
# check WHAT NAME PYTHON: PYTHON asserts on j, the summary of demo NAME
check() {
  python3 -c "import json, sys
j = json.load(open(sys.argv[1]))
$3" "$work/$2/$2.json" || fail "$2: $1"
}
if [ "$set" = fast ]; then
  "$cgrid" demo --help >"$work/help" || fail "demo --help exits $?"
  for d in rae2822 fig4 fig5 fig6 ffd-vs-cgrid wing manifold; do
    grep -qE "^  $d( |$)" "$work/help" || fail "demo --help does not list $d"
  done
  # NACA 0012 -> RAE 2822, 23 + 23 variables: RMS distance down at least 50x
  if demo rae2822; then
    check "RMS reduced less than 50x" rae2822 '
f = j["fit"]
print("rae2822: RMS %.4e -> %.4e (%.1fx), %d variables" % (f["rms_before"], f["rms_after"], f["rms_before"] / f["rms_after"], j["design_variables"]))
assert j["design_variables"] == 46
assert f["rms_before"] >= 50 * f["rms_after"] > 0'
    [ -s "$work/rae2822/rae2822.dv" ] || fail "rae2822 wrote no design vector"
  fi
  # FFD folds where the control grid does not: folded cells of the same mesh
  # (ratio <= 0) or lattice samples with det <= 0 for FFD, none for cgrid;
  # the FFD fit reproduces the shape to RMS 1e-3 (it is not a bad fit that folds)
  if demo ffd-vs-cgrid; then
    check "folding not found for FFD, or found for cgrid" ffd-vs-cgrid '
c, f = j["cgrid"], j["ffd"]
print("ffd-vs-cgrid: folded cells cgrid %d (min ratio %.3f), FFD %d (min ratio %.3f), lattice samples %d" % (c["mesh_folded_cells"], c["mesh_min_ratio"], f["mesh_folded_cells"], f["mesh_min_ratio"], f["lattice_folded_samples"]))
assert c["variables"] == f["variables"]
assert c["mesh_folded_cells"] == 0 and c["mesh_min_ratio"] > 0 and c["grid_min_ratio_after"] > 0
assert f["mesh_folded_cells"] > 0 or f["lattice_folded_samples"] > 0
assert f["fit_rms"] <= 1e-3
assert j["folding_found"] == {"cgrid": False, "ffd": True}'
  fi
  # blocking: every variable of the one-grid layout blocked and the inner
  # surfaces still; the remedy blocks none and moves them by over 1e-3; the
  # outer surfaces (held) move by exactly 0 in both
  if demo fig6; then
    check "blocking diagnosis or remedy" fig6 '
b, r = j["blocked"], j["remedy"]
print("fig6: blocked %d of %d (inner moved %g); remedy %d of %d (inner moved %g, outer %g)" % (b["blocked_variables"], b["design_variables"], b["inner_moved"], r["blocked_variables"], r["design_variables"], r["inner_moved"], r["outer_moved"]))
assert b["blocked_variables"] == b["design_variables"] > 0 and b["inner_moved"] == 0
assert r["blocked_variables"] == 0 and r["inner_moved"] > 1e-3
assert b["outer_moved"] == 0 and r["outer_moved"] == 0'
  fi
  # the wing: no structure point outside the deformed skin (each between
  # the skin's upper and lower points of its column); camber linear from
  # root (unmoved) to tip to 1e-9 of the tip's change
  if demo wing; then
    check "structure outside the skin, or camber not linear" wing '
s = j["structure"]
print("wing: %d structure points, %d outside, largest excursion %.3e; tip change %.4f, linearity deviation %.2e" % (s["points"], s["outside_skin"], s["largest_excursion"], j["tip_max_change"], j["camber_linearity_deviation"]))
assert s["points"] > 0 and s["outside_skin"] == 0 and s["largest_excursion"] < 0 and s["inside_skin"] is True
assert j["root_max_change"] == 0 and j["tip_max_change"] > 0.01
assert j["camber_linearity_deviation"] <= 1e-9 * j["tip_max_change"]'
  fi
  # the manifold: walls planar across the depth to 1e-9 of their largest
  # move with face smoothing; without it they are not (above 1e-4)
  if demo manifold; then
    check "walls not planar" manifold '
print("manifold: walls moved up to %.4f, planarity deviation %.2e (without face smoothing %.2e)" % (j["wall_max_move"], j["planarity_deviation"], j["without_face_smoothing"]["planarity_deviation"]))
assert j["design_variables"] == 14 and j["wall_max_move"] > 0.05
assert j["planarity_deviation"] <= 1e-9 * j["wall_max_move"] and j["planar"] is True
assert j["without_face_smoothing"]["planarity_deviation"] > 1e-4'
  fi
else
  # Fig. 5: the upper surface held by internal boundary conditions moves by
  # exactly 0, at every grid height; the fit cuts the RMS to 0.3 of the start
  if demo fig5; then
    check "held surface moved or fit too poor" fig5 '
f = j["fit"]
print("fig5: RMS %.4e -> %.4e, held moved %r; heights %s" % (f["rms_before"], f["rms_after"], j["held_moved"], [h["held_moved"] for h in j["heights"]]))
assert j["held_moved"] == 0 and j["held_moved_exactly_zero"] is True
assert len(j["heights"]) == 5 and all(h["held_moved"] == 0 for h in j["heights"])
assert f["rms_after"] <= 0.3 * f["rms_before"]'
  fi
  # Fig. 4: held by the cost only: the upper surface moves, but by under 1e-4
  # (a tenth of the target's 1e-3 scale); the heights 0.1 .. 0.5 change the
  # RMS after by under 10 % ("very little effect")
  if demo fig4; then
    check "fig4 bounds" fig4 '
f, hs = j["fit"], [h["rms_after"] for h in j["heights"]]
print("fig4: RMS %.4e -> %.4e, upper surface moved %.3e; RMS by height %s" % (f["rms_before"], f["rms_after"], j["held_moved"], hs))
assert 0 < j["held_moved"] < 1e-4
assert f["rms_after"] <= 0.3 * f["rms_before"]
assert len(hs) == 5 and max(hs) <= 1.10 * min(hs)'
  fi
fi
[ "$fails" = 0 ] && echo "cli_gallery_test ($set): all passed"
exit "$fails"
