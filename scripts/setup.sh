#!/usr/bin/env bash
# Installs what dembreak needs on a stock Debian machine (idempotent): HDF5 headers and
# pkg-config for the hdf5 crate, Python's venv module when the system Python lacks it, and a
# project virtual environment ($DEMBREAK_VENV, default .venv/; see scripts/venv.sh) with the
# pinned packages of scripts/requirements.txt. Never installs into the system Python.
# The base interpreter is $DEMBREAK_BASE_PYTHON, else the first python3 on PATH.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/venv.sh
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
apt_updated=0
apt_install() {
  [ $apt_updated -eq 1 ] || { $SUDO apt-get update -qq; apt_updated=1; }
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "$@"
}
need_apt=()
dpkg -s libhdf5-dev >/dev/null 2>&1 || need_apt+=(libhdf5-dev)
dpkg -s pkg-config >/dev/null 2>&1 || need_apt+=(pkg-config)
command -v python3 >/dev/null 2>&1 || need_apt+=(python3)
[ ${#need_apt[@]} -eq 0 ] || apt_install "${need_apt[@]}"

base=${DEMBREAK_BASE_PYTHON:-$(command -v python3)}
stamp=$DEMBREAK_VENV/.dembreak-requirements
want=$(sha256sum scripts/requirements.txt | cut -d' ' -f1)
if [ -x "$DEMBREAK_PYTHON" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
  exit 0
fi
if [ ! -x "$DEMBREAK_PYTHON" ]; then
  if ! "$base" -c "import ensurepip, venv" >/dev/null 2>&1; then
    if [ "$(readlink -f "$base")" = "$(readlink -f /usr/bin/python3)" ]; then
      # Debian's python3 ships venv and ensurepip in python3-venv.
      apt_install python3-venv
    else
      echo "setup.sh: $base has no venv/ensurepip module; install it, or set DEMBREAK_BASE_PYTHON" >&2
      exit 1
    fi
  fi
  echo "setup.sh: creating the virtual environment $DEMBREAK_VENV from $base ($("$base" --version 2>&1))"
  rm -rf "$DEMBREAK_VENV"
  "$base" -m venv "$DEMBREAK_VENV"
fi
echo "setup.sh: installing scripts/requirements.txt into $DEMBREAK_VENV"
"$DEMBREAK_PYTHON" -m pip install -q -r scripts/requirements.txt
echo "$want" > "$stamp"
