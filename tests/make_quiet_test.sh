#!/bin/sh
# `make demo` prints no "Entering/Leaving directory" lines, from its own
# recursive makes or the ones `cmake --build` runs, and keeps its real
# output. Run with stand-ins: a cmake whose --build runs a recursive make
# in the build folder (as CMake's Makefiles generator does), a cgrid that
# echoes, tools/deps.sh that has nothing to install.
# args: source dir
set -u
src=$(cd "$1" && pwd)
work=$(mktemp -d /tmp/cgrid-make-quiet-XXXXXX)
. "$(dirname "$0")/cli_lib.sh" # fail, run
mkdir -p "$work/bin" "$work/tools" "$work/fake"
cat > "$work/bin/cmake" <<'S'
#!/bin/sh
[ "$1" = --build ] && exec make -C "$2" -f probe.mk
exit 0
S
printf 'all:\n\t@$(MAKE) -C sub -f ../probe.mk inner\ninner:\n\t@echo "[100%%] Built target cgrid"\n' \
  > "$work/fake/probe.mk"
mkdir -p "$work/fake/sub"
printf '#!/bin/sh\necho "cgrid $*"\n' > "$work/fake/cgrid"
echo 'exit 0' > "$work/tools/deps.sh"
ln -s "$src/fuzz" "$work/fuzz" # the Makefile reads fuzz/targets.txt
chmod +x "$work/bin/cmake" "$work/fake/cgrid"
cd "$work" || exit 1
unset MAKEFLAGS MAKELEVEL MFLAGS
run 0 "make demo" -- env PATH="$work/bin:$PATH" make -f "$src/Makefile" demo BUILD=fake DEMO_OUT=d
grep -qE "(Entering|Leaving) directory" "$work/out" "$work/err" && { fail "make demo printed directory lines"; cat "$work/out" "$work/err"; }
grep -qF "[100%] Built target cgrid" "$work/out" || fail "make demo lost the build's output"
grep -qF "cgrid demo -o d" "$work/out" || fail "make demo lost the demo's output"
[ -s "$work/err" ] && { fail "make demo wrote to stderr"; cat "$work/err"; }
cd / && rm -rf "$work"
[ "$fails" = 0 ] && echo "make_quiet_test: all passed"
[ "$fails" = 0 ]
