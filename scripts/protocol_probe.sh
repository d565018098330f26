#!/usr/bin/env bash
# One protocol probe (departures from the paper that may make the latent used): pretrain a
# variant with overrides on a collected dataset, evaluate it on held-out windows, print the
# informativeness line (z vs z = 0 gap, ‖μ‖, collapse, R_rev, PSNR).
#
#   DATA=runs/demo/data scripts/protocol_probe.sh NAME VARIANT STEPS [hydra overrides...]
#   DATA=runs/demo/data scripts/protocol_probe.sh nr_early dlam_no_relations 1500 \
#       model_size.fusion=early model.rec_change_weight=10
#   DATA=runs/results/metaworld_gripper/data CAMERA=gripperPOV LR=1e-3 \
#       scripts/protocol_probe.sh si_dlam dlam 1500 model_size.fusion=early \
#       model.scale_invariant_relations=true
#
# CAMERA (default corner2) is the evaluated view, LR (default 5e-4) the peak learning rate,
# BATCH (default 16) the batch size. The evaluation is that of the results scripts (gap 10,
# 128 held-out windows), so a probe's line compares with their tables.
# Runs on one thread (two spin against any other job on a 2-core machine); outputs go to
# ${OUT:-runs/probe}/NAME (checkpoints, CSV logs, metrics.json, report.md).
set -euo pipefail
name=$1 variant=$2 steps=$3
shift 3
cd "$(dirname "$0")/.."
data=${DATA:?set DATA to a dataset made by python -m dlam.recipes.collect}
out=${OUT:-runs/probe}/$name
py=${PYTHON:-.venv/bin/python}
export OMP_NUM_THREADS=1 MUJOCO_GL=${MUJOCO_GL:-osmesa}
"$py" -m dlam.recipes.pretrain model="$variant" data=metaworld data.path="$data" sampler.gaps=10 \
  trainer.steps="$steps" trainer.batch_size="${BATCH:-16}" trainer.num_threads=1 \
  trainer.checkpoint_every="$steps" trainer.log_every=50 trainer.progress=false \
  optim.warmup_steps=40 optim.lr="${LR:-5e-4}" output_dir="$out/pretrain" "$@"
"$py" -m dlam.recipes.evaluate checkpoint="$out/pretrain" data_path="$data" camera="${CAMERA:-corner2}" \
  gap=10 num_windows=128 precision=auto plots=false out_dir="$out/eval"
"$py" - "$out/eval/metrics.json" "$name" <<'PY'
import json, sys
metrics, name = json.load(open(sys.argv[1])), sys.argv[2]
info, bands = metrics["informativeness"], metrics["bands"]
print(
    f"{name}: gap_vs_zero_db={info['gap_zero_db_mean']:.4f} "
    f"gap_vs_shuffled_db={info['gap_shuffled_db_mean']:.4f} mean_norm={info['mean_norm']:.4f} "
    f"collapsed={info['collapsed']} r_rev(1k-2k)={bands['1k-2k']['r_rev']:.3f} "
    f"cumulative_psnr(3k-5k)={bands['3k-5k']['cumulative_psnr']:.2f} "
    f"copy_source_psnr(3k-5k)={bands['3k-5k']['copy_source_psnr']:.2f}"
)
PY
