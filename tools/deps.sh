#!/bin/sh
# Installs the Debian packages the build needs, only those that are
# missing. Needs root (or sudo) when something is missing; prints the list
# otherwise. `deps.sh test` adds what only the tests use (a browser for the
# service's page).
set -e
PKGS="cmake make gcc clang libclang-rt-14-dev libomp-dev pkg-config pocl-opencl-icd ocl-icd-opencl-dev opencl-headers libcairo2-dev libyaml-dev libcgns-dev libinih-dev liblapacke-dev libnlopt-dev libxxhash-dev libmicrohttpd-dev libjansson-dev libopenmpi-dev openmpi-bin python3-numpy python3-venv openssl"
[ "${1:-}" = test ] && PKGS="$PKGS chromium chromium-driver python3-selenium"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "deps: installing:$missing"
if [ "$(id -u)" = 0 ]; then SUDO=""; elif command -v sudo >/dev/null; then SUDO="sudo"; else
  echo "deps: not root and no sudo; install these packages:$missing" >&2; exit 1; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends $missing
