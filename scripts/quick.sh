#!/usr/bin/env bash
# The main job: the quick criterion study (all four breakage criteria on the paper's sample),
# written to runs/quick/ (git-ignored; the committed results/quick/ is made with
# `--out results/quick`). Installs what is missing first. Extra arguments go to `dembreak run`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo run --release -- run campaigns/quick.yaml "$@"
