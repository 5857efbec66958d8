#!/usr/bin/env bash
# The test command: installs what is missing, checks formatting and lints, runs every test,
# then the one-node Slurm check (tests/it/slurm.rs, scripts/slurm-check.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
# Setup with the system Python first on PATH, as on a stock Debian machine: a fresh clone's
# project virtual environment is made from /usr/bin/python3 (installing python3-venv if
# needed). Only setup: cargo stays the one found on the caller's PATH (rustup's). Every test
# then runs Python as scripts/python (that environment), whatever PATH says; under CI=true a
# test fails when it lacks a module (h5py round trips, VTK's reader).
PATH="/usr/bin:$PATH" bash scripts/setup.sh
echo "test.sh: project Python: $(scripts/python -c 'import sys, h5py, vtk; print(sys.executable, sys.version.split()[0], "from", sys.base_prefix, "| h5py", h5py.__version__, "| vtk", vtk.vtkVersion.GetVTKVersion())')"
cargo fmt --all -- --check
cargo clippy --all-targets -- -D warnings
cargo test
# The Slurm check installs slurm-wlm and munge and starts daemons: run on its own, with its
# output shown. It says plainly when it cannot run here (and then does not fail).
cargo test --test it slurm:: -- --ignored --nocapture
