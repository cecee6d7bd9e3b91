#!/bin/sh
# cgrid serve end to end (tests/serve_test.py; with --page, the page in a
# browser: tests/serve_page_test.py): needs a python3 with numpy (and
# selenium); without one the test is skipped (77), never passed.
# usage: cli_serve_test.sh [--page] CGRID SOURCE_DIR DATA_DIR
set -e
SCRIPT=serve_test.py
if [ "$1" = "--page" ]; then SCRIPT=serve_page_test.py; shift; fi
CGRID=$1
SRC=$2
PY=""
for p in python3 /usr/bin/python3; do
  if command -v "$p" >/dev/null 2>&1 && "$p" -c 'import numpy' 2>/dev/null; then PY=$p; break; fi
done
if [ -z "$PY" ]; then
  echo "cli_serve_test: no python3 with numpy (apt-get install python3-numpy): skipped"
  exit 77
fi
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$PY" "$SRC/tests/$SCRIPT" "$CGRID" "$SRC" "$WORK"
