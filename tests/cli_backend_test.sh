#!/bin/sh
# Which backend a device string picks. Args: cgrid, source and data
# folders, then "opencl" (the OpenCL backend is built in) or "none" (a
# build with -DCGRID_WITH_OPENCL=OFF). "ref" never touches the OpenCL
# loader: an ICD file naming a library that does not exist shows, in the
# dynamic linker's log, every attempt to load it.
set -u
cgrid="$1"
src=$(cd "$2" && pwd)
mode="$4"
work=$(mktemp -d /tmp/cgrid-cli-backend-XXXXXX)
trap 'rm -rf "$work"' EXIT
unset CGRID_DEBUG
. "$(dirname "$0")/cli_lib.sh" # fail, run
has() { grep -qF -- "$1" "$work/$3" || { fail "$2: $3 lacks '$1'"; cat "$work/$3"; }; }

mkdir "$work/icd"
echo "libcgrid-no-such-icd.so" >"$work/icd/fake.icd"
case "$mode" in
opencl)
  # the loader is reached where devices are listed, never for ref
  export OCL_ICD_VENDORS="$work/icd"
  LD_DEBUG=libs run 0 "info lists devices" -- env CGRID_DEVICE= "$cgrid" info
  has "libcgrid-no-such-icd" "info asks the OpenCL loader" err
  has "devices: unavailable:" "info without a platform" out
  LD_DEBUG=libs run 0 "default device" -- env CGRID_DEVICE= "$cgrid" check "$src/examples/naca0012.yaml"
  has "libcgrid-no-such-icd" "the default device asks the OpenCL loader" err
  LD_DEBUG=libs run 0 "ref" -- env CGRID_DEVICE=ref "$cgrid" check "$src/examples/naca0012.yaml"
  grep -q "libcgrid-no-such-icd" "$work/err" && fail "CGRID_DEVICE=ref reached the OpenCL loader"
  # a backend's name without devices: an environment failure (exit 1)
  run 1 "opencl without a platform" -- env CGRID_DEVICE=opencl "$cgrid" info
  has "CGRID_DEVICE: backend 'opencl' has no device: no OpenCL platform found" "why" err
  unset OCL_ICD_VENDORS
  # with the machine's platforms: the backend's default device
  if [ "$("$cgrid" info | grep -c '^\[[0-9]')" -gt 0 ]; then
    run 0 "opencl" -- env CGRID_DEVICE=opencl "$cgrid" info
    # a string the driver does not give (PoCL's 65-byte device version) is
    # left out, not shown as '?'
    grep -E '(^| )\?(,|$)' "$work/out" && fail "info shows an unknown field as '?'"
    grep "CGRID_DEVICE=opencl selects:" "$work/out" | grep -q "reference" &&
      fail "CGRID_DEVICE=opencl selected the reference path"
  fi
  ;;
none)
  run 0 "info" -- env CGRID_DEVICE= "$cgrid" info
  has "OpenCL is not built in" "info says why there are no devices" out
  has "[ref] (default) plain C reference path" "ref is the default" out
  run 1 "opencl" -- env CGRID_DEVICE=opencl "$cgrid" info
  has "CGRID_DEVICE: backend 'opencl' has no device: OpenCL is not built in" "opencl" err
  run 2 "gpu" -- env CGRID_DEVICE=gpu "$cgrid" info
  has "CGRID_DEVICE: unknown device 'gpu'; available: ref (plain C reference path); opencl: OpenCL is not built in" "gpu" err
  run 0 "ref" -- env CGRID_DEVICE=ref "$cgrid" info
  has "CGRID_DEVICE=ref selects: ref (plain C reference path)" "ref selected" out
  run 0 "a case on the default device" -- env CGRID_DEVICE= "$cgrid" check "$src/examples/naca0012.yaml"
  # nothing of OpenCL linked in
  if command -v ldd >/dev/null; then
    ldd "$cgrid" | grep -qi opencl && fail "the cgrid binary links an OpenCL library"
  fi
  ;;
*)
  echo "usage: cli_backend_test.sh CGRID SRC DATA opencl|none"
  exit 2
  ;;
esac
[ "$fails" = 0 ] || { echo "$fails failure(s)"; exit 1; }
echo "backend selection ($mode): all passed"
