#!/bin/sh
# One short GPU check: run on the GPU machine from the repository root
# with the bundle of tools/device_bundle.sh carried (default
# device-bundle/). Finds the NVIDIA OpenCL driver, points the ocl-icd loader
# at it, then runs the OpenCL parity suites and the benchmarks on DEVICE
# (default gpu; the reference path is skipped where a bench has it), each
# under a time limit, writing logs and JSON lines to $OUT (default
# device-out/). Total well under 10 minutes.
set -u
B=${BUNDLE:-device-bundle}
OUT=${OUT:-device-out}
DEV=${DEVICE:-gpu}
mkdir -p "$OUT"
log() { echo "$*" | tee -a "$OUT/summary.txt"; }
drv=""
for d in /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib /usr/local/nvidia/lib64 /usr/local/cuda/lib64; do
  f=$(ls "$d"/libnvidia-opencl.so* 2>/dev/null | head -n 1)
  [ -n "$f" ] && drv=$f && break
done
[ -z "$drv" ] && drv=$(ldconfig -p 2>/dev/null | awk '/libnvidia-opencl/ {print $NF; exit}')
log "driver: ${drv:-none found}"
if [ -n "$drv" ]; then
  mkdir -p "$OUT/icd"
  echo "$drv" > "$OUT/icd/nvidia.icd"
  OCL_ICD_VENDORS=$(cd "$OUT/icd" && pwd)
  export OCL_ICD_VENDORS
fi
LD_LIBRARY_PATH="$(cd "$B/lib" && pwd)${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export LD_LIBRARY_PATH CGRID_TABLE_CACHE=0 OMP_WAIT_POLICY=passive
export XDG_CACHE_HOME="$OUT/cache" CGRID_TEST_OPENCL_DEVICE="$DEV" CGRID_DEVICE="$DEV"
export CGRID_BENCH_BACKENDS=opencl
command -v nvidia-smi >/dev/null && nvidia-smi -L >> "$OUT/summary.txt" 2>&1
run() { # limit name command...
  lim=$1 name=$2
  shift 2
  start=$(date +%s)
  timeout "$lim" "$@" > "$OUT/$name.out" 2>&1
  rc=$?
  log "$name: rc $rc, $(($(date +%s) - start)) s"
}
for t in test_smooth_parity test_solvers test_model_parity test_point_order test_table_free; do
  run 60 "$t" "$B/bin/$t"
done
run 180 bench_interp "$B/bin/bench_interp" "$DEV"
CGRID_BENCH_GRIDS=0,1 CGRID_BENCH_SOLVERS=sor,mg run 90 bench_solvers "$B/bin/bench_solvers" "$DEV"
run 90 bench_vjp "$B/bin/bench_vjp" "$DEV"
run 60 bench_ffd "$B/bin/bench_ffd" "$DEV"
run 60 bench_deform "$B/bin/bench_deform" "$DEV"
log "done"
