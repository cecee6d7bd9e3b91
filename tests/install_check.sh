#!/bin/sh
# cmake --install into a scratch prefix, then build a consumer two ways:
# find_package(cgrid) with the exported targets, and pkg-config.
set -eu
build="$1"; src="$2"; work="$build/install-check"
rm -rf "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$src/tests/consumer" -B "$work/cmake" -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/cmake" >/dev/null
LD_LIBRARY_PATH="$work/prefix/lib:${LD_LIBRARY_PATH:-}" "$work/cmake/consumer"
libdir=$(ls -d "$work"/prefix/lib*/pkgconfig | head -1)
cc $(PKG_CONFIG_PATH="$libdir" pkg-config --cflags cgrid) "$src/tests/consumer/main.c" \
   -o "$work/consumer-pc" $(PKG_CONFIG_PATH="$libdir" pkg-config --libs cgrid)
LD_LIBRARY_PATH="$(dirname "$libdir"):${LD_LIBRARY_PATH:-}" "$work/consumer-pc"
echo "install check: find_package and pkg-config consumers ran"
