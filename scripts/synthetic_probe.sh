#!/usr/bin/env bash
# One probe of the departures from the paper on the synthetic panning video (no simulator, no
# dataset): pretrain a variant for 600 steps (B = 16, lr 1e-3, k = 4, 64 px) with hydra overrides,
# evaluate it on held-out panning video of another seed, print the informativeness line (z vs z = 0
# and vs another window's z, ‖μ‖, collapse, R_rev, R_comp, direct vs copy-source PSNR,
# displacement-probe R²). ~6 min on one thread.
#
#   scripts/synthetic_probe.sh nr_early dlam_no_relations model_size.fusion=early
#   scripts/synthetic_probe.sh dlam_late dlam
#
# Outputs in ${OUT:-runs/synthetic_probe}/NAME.
set -euo pipefail
name=$1 variant=$2
shift 2
cd "$(dirname "$0")/.."
out=${OUT:-runs/synthetic_probe}/$name
py=${PYTHON:-.venv/bin/python}
export OMP_NUM_THREADS=1
"$py" -m dlam.recipes.pretrain model="$variant" data=synthetic data.video=translation \
  trainer.steps="${STEPS:-600}" trainer.batch_size=16 trainer.num_threads=1 \
  trainer.checkpoint_every="${STEPS:-600}" trainer.log_every=50 trainer.progress=false \
  optim.warmup_steps=40 optim.lr=1e-3 output_dir="$out/pretrain" "$@"
"$py" -m dlam.recipes.evaluate checkpoint="$out/pretrain" synthetic=true \
  synthetic_data.video=translation gap=4 num_windows=64 precision=auto plots=false \
  out_dir="$out/eval"
"$py" - "$out/eval/metrics.json" "$name" <<'PY'
import json, sys
metrics, name = json.load(open(sys.argv[1])), sys.argv[2]
info, bands = metrics["informativeness"], metrics["bands"]
print(
    f"{name}: gap_vs_zero_db={info['gap_zero_db_mean']:.3f} "
    f"gap_vs_shuffled_db={info['gap_shuffled_db_mean']:.3f} mean_norm={info['mean_norm']:.3f} "
    f"collapsed={info['collapsed']} r_rev(1k-2k)={bands['1k-2k']['r_rev']:.3f} "
    f"r_comp(1k-2k)={bands['1k-2k']['r_comp']:.3f} "
    f"direct_psnr(3k-5k)={bands['3k-5k']['direct_psnr']:.2f} "
    f"copy_source_psnr(3k-5k)={bands['3k-5k']['copy_source_psnr']:.2f} "
    f"displacement_probe_r2={metrics['action_probe'].get('r2_mean')}"
)
PY
