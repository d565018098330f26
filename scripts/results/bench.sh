#!/usr/bin/env bash
# The throughput section of docs/RESULTS.md: python -m dlam.bench pretrain-step on the pretraining
# configuration the results use (CPU preset, early fusion, batch 16) and on issue 2's reference
# configuration (CPU preset as shipped: late fusion, batch 32; eager at 1 and 2 threads, and
# torch.compile), each with the profiled split of a step, and the flow-matching actor's chunk
# latency at batch 1 (python -m dlam.bench policy), on an otherwise idle machine.
# Output: runs/results/bench/<cpu kind>/<name>.txt (first line: the command; second: the CPU).
# Each pretrain-step runs in the precision precision=auto chooses on this CPU (bf16 only where native).
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/results/common.sh
# one folder per kind of CPU (amx, avx2, ...): timings compare only within one kind
out=${OUT:-runs/results/bench/$("$py" -c "from dlam.bench.timing import cpu_kind; print(cpu_kind())")}
mkdir -p "$out"
bench() {
  local name=$1 command=$2
  shift 2
  { echo "python -m dlam.bench $command $*"; "$py" -m dlam.bench "$command" "$@"; } \
    >"$out/$name.txt"
  tail -1 "$out/$name.txt"
}
bench early_fusion_b16 pretrain-step --fusion early --batch-size 16 --threads 1 --steps 10 --breakdown
bench late_fusion_b16 pretrain-step --fusion late --batch-size 16 --threads 1 --steps 10 --breakdown
bench late_fusion_b32 pretrain-step --fusion late --batch-size 32 --threads 1 --steps 6 --breakdown
bench late_fusion_b32_2threads pretrain-step --fusion late --batch-size 32 --threads 2 --steps 6 --breakdown
bench late_fusion_b32_compile pretrain-step --fusion late --batch-size 32 --threads 1 --steps 6 --compile
bench late_fusion_b32_max_autotune pretrain-step --fusion late --batch-size 32 --threads 1 --steps 6 --compile \
  --compile-mode max-autotune
bench policy_chunk_latency policy --threads 1 --repeats 30
