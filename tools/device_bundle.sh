#!/bin/sh
# Prepares what a GPU machine needs to run tools/device_check.sh: the
# OpenCL parity suites and the benchmarks from BUILD, and the shared
# libraries they load that are not glibc (the ocl-icd loader among them, in
# case the machine has none), in OUT (default device-bundle/, ignored by
# git: copy it along with the repository). Usage: tools/device_bundle.sh [BUILD] [OUT]
set -eu
BUILD=${1:-build}
OUT=${2:-device-bundle}
rm -rf "$OUT"
mkdir -p "$OUT/bin" "$OUT/lib"
for t in test_smooth_parity test_model_parity test_solvers test_point_order test_table_free; do
  cp "$BUILD/tests/$t" "$OUT/bin/"
done
cp "$BUILD"/bench/bench_* "$OUT/bin/" 2>/dev/null || true
rm -f "$OUT"/bin/*.cmake
for f in "$OUT"/bin/*; do
  ldd "$f" | awk '$3 ~ /^\// {print $3}'
done | sort -u | while read -r lib; do
  case "$(basename "$lib")" in
    libc.so* | libm.so* | libpthread.so* | libdl.so* | librt.so* | ld-linux*) ;;
    *) cp -L "$lib" "$OUT/lib/" ;;
  esac
done
du -sh "$OUT"
