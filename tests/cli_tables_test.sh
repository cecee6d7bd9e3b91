#!/bin/sh
# The tables behind the CLI: every command of host/cli/main.c's command
# table appears in `cgrid --help` (which is generated from it) and answers
# its own --help; the exit code of a failure comes from the status class
# (2 bad input, 1 failure).
set -u
cgrid="$1"; src=$(cd "$2" && pwd)
work=$(mktemp -d /tmp/cgrid-cli-tables-XXXXXX)
export CGRID_DEVICE=ref
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# The table's names, read from its source lines ({"name", "args", ...}).
names=$(sed -n 's/^ *{"\([a-z0-9_-]*\)", "[^"]*", "[^"]*", [a-z_]*},$/\1/p' "$src/host/cli/main.c")
[ "$(echo "$names" | wc -w)" -ge 13 ] || fail "command table: found only '$names' in host/cli/main.c"
"$cgrid" --help >"$work/help" 2>&1 || fail "cgrid --help: exit $?"
for n in $names; do
  grep -qE "^  $n( |\$)" "$work/help" || fail "cgrid --help does not list '$n'"
  "$cgrid" "$n" --help >"$work/out" 2>&1; rc=$?
  [ "$rc" = 0 ] || fail "cgrid $n --help: exit $rc"
  [ -s "$work/out" ] || fail "cgrid $n --help: no output"
done
# and lists nothing else: one line per command between "commands:" and the blank line
listed=$(sed -n '/^commands:$/,/^$/p' "$work/help" | grep -c '^  [a-z]')
[ "$listed" = "$(echo "$names" | wc -w)" ] || fail "cgrid --help lists $listed commands, the table has $(echo "$names" | wc -w)"
"$cgrid" no-such-command >"$work/out" 2>"$work/err"; rc=$?
[ "$rc" = 2 ] || fail "unknown command: exit $rc, expected 2"
grep -q "^  deform " "$work/err" || fail "unknown command: no command list on stderr"

# Exit codes from the status classes: a malformed case (CGRID_ERR_PARSE,
# bad input) exits 2; an output that cannot be written (CGRID_ERR_WRITE,
# failure) exits 1.
printf 'grids:\n  - name: [\n' >"$work/bad.yaml"
"$cgrid" check "$work/bad.yaml" >"$work/out" 2>&1; rc=$?
[ "$rc" = 2 ] || { fail "malformed case: exit $rc, expected 2"; cat "$work/out"; }
: >"$work/afile" # a file where a folder should be: mkdir fails (also as root)
"$cgrid" demo -o "$work/afile/out" >"$work/out" 2>&1; rc=$?
[ "$rc" = 1 ] || { fail "unwritable output: exit $rc, expected 1"; cat "$work/out"; }
grep -q CGRID_ERR_WRITE "$work/out" || { fail "unwritable output: not CGRID_ERR_WRITE"; cat "$work/out"; }
rm -rf "$work"
[ "$fails" = 0 ] && echo "cli_tables_test: all passed"
[ "$fails" = 0 ]
