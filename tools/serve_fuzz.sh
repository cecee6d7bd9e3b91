#!/bin/sh
# Fuzz `cgrid serve` from its OpenAPI document with schemathesis (pip install
# schemathesis): fails on a 5xx, an undocumented status or content type, or
# an answer that does not match its schema. Build with -DCGRID_SANITIZE=ON to
# catch memory errors too. Traffic to 127.0.0.1 only.
# usage: tools/serve_fuzz.sh CGRID [CASE] [EXAMPLES]
set -e
CGRID=$1
CASE=${2:-examples/naca0012.yaml}
N=${3:-50}
ST=$(command -v schemathesis || command -v st || true)
[ -n "$ST" ] || { echo "serve_fuzz: schemathesis is not installed (pip install schemathesis)"; exit 77; }
OUT=$(mktemp)
"$CGRID" serve "$CASE" --port 0 >"$OUT" &
PID=$!
trap 'kill $PID 2>/dev/null; rm -f "$OUT"' EXIT
i=0
while ! grep -q "listening on" "$OUT" && [ $i -lt 120 ]; do sleep 1; i=$((i + 1)); done
BASE=$(sed -n 's/.*listening on \(http[^ ]*\).*/\1/p' "$OUT")
[ -n "$BASE" ] || { echo "serve_fuzz: the service did not start"; exit 1; }
# a point set, so that the point-set routes have a name to reach
curl -s -o /dev/null -X POST -H 'Content-Type: application/json' \
  -d '{"name": "fuzz", "points": [[0.1, 0.1], [0.5, -0.1]]}' "$BASE/v1/pointsets"
"$ST" run "$BASE/v1/openapi.json" --max-examples "$N" -w 2 \
  --checks not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance
kill -TERM $PID
wait $PID
