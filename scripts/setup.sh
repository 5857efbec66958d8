#!/usr/bin/env bash
# Installs what dembreak needs on a fresh Debian machine (idempotent):
# HDF5 headers for the hdf5 crate, and the Python packages of scripts/requirements.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
need_apt=()
dpkg -s libhdf5-dev >/dev/null 2>&1 || need_apt+=(libhdf5-dev)
dpkg -s pkg-config >/dev/null 2>&1 || need_apt+=(pkg-config)
if [ ${#need_apt[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}"
fi
if ! python3 -c "import h5py, numpy, matplotlib" >/dev/null 2>&1; then
  python3 -m pip install -q -r scripts/requirements.txt
fi
