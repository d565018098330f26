#!/usr/bin/env bash
# The throughput section of docs/RESULTS.md: python -m dlam.bench pretrain-step on the pretraining
# configuration the results use (CPU preset, early fusion, batch 16), at one thread, on an
# otherwise idle machine. Output: runs/results/bench/<name>.txt (first line: the command).
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/results/common.sh
out=${OUT:-runs/results/bench}
mkdir -p "$out"
bench() {
  local name=$1
  shift
  { echo "python -m dlam.bench pretrain-step $*"; "$py" -m dlam.bench pretrain-step "$@"; } \
    >"$out/$name.txt"
  tail -1 "$out/$name.txt"
}
bench early_fusion_b16 --fusion early --batch-size 16 --threads 1 --steps 10
bench late_fusion_b16 --fusion late --batch-size 16 --threads 1 --steps 10
