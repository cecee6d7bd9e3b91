#!/bin/sh
# Fuzz `cgrid serve` from its OpenAPI document with schemathesis (pip install
# schemathesis): fails on a 5xx, an undocumented status or content type, an
# answer that does not match its schema, or a server that does not exit 0
# after SIGTERM. Build with -DCGRID_SANITIZE=ON (and halt_on_error=1 in
# ASAN_OPTIONS and UBSAN_OPTIONS) to catch memory errors and UB too: any
# sanitizer report fails the run. Traffic to 127.0.0.1 only. Schemathesis
# keeps its crash cache in .schemathesis/ beside CGRID.
# usage: tools/serve_fuzz.sh CGRID [CASE] [EXAMPLES]
set -e
CGRID=$(realpath "$1")
CASE=$(realpath "${2:-examples/naca0012.yaml}")
N=${3:-50}
ST=$(command -v schemathesis || command -v st || true)
[ -n "$ST" ] || { echo "serve_fuzz: schemathesis is not installed (pip install schemathesis)"; exit 77; }
LOG=$(mktemp)
CONF=$(mktemp)
PID=
cleanup() {
  [ -z "$PID" ] || kill "$PID" 2>/dev/null || true
  rm -f "$LOG" "$CONF"
}
trap cleanup EXIT
trap 'exit 143' INT TERM
fail() {
  echo "serve_fuzz: $1; the service's output:"
  cat "$LOG"
  exit 1
}
"$CGRID" serve "$CASE" --port 0 >"$LOG" 2>&1 &
PID=$!
i=0
while ! grep -q "listening on" "$LOG" && [ $i -lt 120 ]; do sleep 1; i=$((i + 1)); done
BASE=$(sed -n 's/.*listening on \(http[^ ]*\).*/\1/p' "$LOG")
[ -n "$BASE" ] || fail "the service did not start"
# a point set, so that the point-set routes have a name to reach
curl -s -o /dev/null -X POST -H 'Content-Type: application/json' \
  -d '{"name": "fuzz", "points": [[0.1, 0.1], [0.5, -0.1]]}' "$BASE/v1/pointsets"
# The case's own names (grids, geometries, point sets) for half the {name}
# path parameters of their routes, so that what is behind them is reached,
# not only the 404 of an unknown name.
curl -s "$BASE/v1/info" | python3 -c 'import json, sys
d = json.load(sys.stdin)
for k in ("grids", "geometries", "pointsets"):
    if d[k]:
        print("[dictionaries.%s]\nvalues = %s" % (k, json.dumps([g["name"] for g in d[k]])))
for k in ("grids", "geometries", "pointsets"):
    if d[k]:
        print("[[operations]]\ninclude-path-regex = \"^/v1/%s/\"" % k)
        print("parameters = { \"path.name\" = { dictionary = \"%s\", probability = 0.5 } }" % k)' >"$CONF"
# One worker: with two, hypothesis parses its lambdas' sources (ast.parse)
# from two threads at once, which CPython 3.11's AST constructor does not
# survive ("SystemError: AST constructor recursion depth mismatch",
# cpython gh-106905) and schemathesis reports as a runtime error.
rc=0
(cd "$(dirname "$CGRID")" && "$ST" --config-file "$CONF" run "$BASE/v1/openapi.json" --max-examples "$N" -w 1 \
  --checks not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance) || rc=$?
kill -TERM "$PID" 2>/dev/null || fail "the service died during the run"
src=0
wait "$PID" || src=$?
PID=
[ "$rc" = 0 ] || fail "schemathesis failed (exit $rc)"
[ "$src" = 0 ] || fail "the service exited $src after SIGTERM"
! grep -q -E 'Sanitizer|runtime error:' "$LOG" || fail "a sanitizer report"
echo "serve_fuzz: passed ($N examples per operation)"
