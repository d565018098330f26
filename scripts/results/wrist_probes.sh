#!/usr/bin/env bash
# The wrist-camera protocol probes of docs/RESULTS.md (issue 7), one knob at a time on the
# gripperPOV video of `CAMERA=gripperPOV ... scripts/results/metaworld.sh` (which must have run:
# its data are reused), all compared on the same held-out windows, one thread per run.
#   ROUND=1 (default): dlam with scale-invariant relations at 1500 (three training seeds), 3000
#     and 6000 steps (the budget trend, everything else fixed), at 1500 steps with decoder
#     source masking, with twice the learning rate and with the prior ramped in, and
#     dlam_no_relations with the KL prior switched off (is the prior what collapses it?) and
#     with the prior weight ramped in over the first half of the run (KL annealing).
#   ROUND=2: the decoder's access to the latent (the means broadcast to every source token),
#     for lam and dlam.
#   ROUND=3: on the video of `NOISE=0.5 CAMERA=gripperPOV ... metaworld.sh` (experts with held
#     action noise): dlam with a second training seed, without its KL prior, and with the
#     decoder reading the means at unit scale (model_size.decoder_latent_norm; three training
#     seeds, also at 3000 steps and with the relation weights ramped in).
# Resumable: rerunning skips what is finished. PROBES="dlam_6000" runs a subset (no comparison).
#
#   scripts/results/wrist_probes.sh               # ~2.5 h on one core
#   ROUND=2 scripts/results/wrist_probes.sh       # ~30 min on one core
#   ROUND=3 scripts/results/wrist_probes.sh       # ~1.5 h on one core
#
# Then: python -m dlam.recipes.results (regenerates docs/RESULTS.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/results/common.sh
export MUJOCO_GL=${MUJOCO_GL:-osmesa}
round=${ROUND:-1}
seed=0
si=model.scale_invariant_relations=true
# name variant steps lr overrides (in comparison order; the overrides come last and win);
# links: name=DIR, a probe that is the identical finished run DIR of another section (linked by
# reuse_run after checking its saved config, not retrained)
video=runs/results/metaworld_gripper/data  # whose held-out windows every probe is compared on
case $round in
1)
  out=${OUT:-runs/results/metaworld_gripper_probes}
  probes=(
    "dlam_1500 dlam 1500 1e-3 $si"
    "dlam_1500_seed1 dlam 1500 1e-3 $si trainer.seed=1"
    "dlam_1500_seed2 dlam 1500 1e-3 $si trainer.seed=2"
    "dlam_3000 dlam 3000 1e-3 $si"
    "dlam_6000 dlam 6000 1e-3 $si"
    "dlam_mask50 dlam 1500 1e-3 $si model_size.decoder_source_mask_ratio=0.5"
    "dlam_lr2e-3 dlam 1500 2e-3 $si"
    "dlam_prior_warmup dlam 1500 1e-3 $si model.prior_warmup_steps=750"
    "dlam_no_relations_1500 dlam_no_relations 1500 1e-3"
    "dlam_no_relations_prior0 dlam_no_relations 1500 1e-3 model.prior_coef=0"
    "dlam_no_relations_prior_warmup dlam_no_relations 1500 1e-3 model.prior_warmup_steps=750"
  )
  links=(dlam_1500=runs/results/metaworld_gripper_si/seed0/dlam
    dlam_no_relations_1500=runs/results/metaworld_gripper/seed0/dlam_no_relations)
  ;;
2)
  out=${OUT:-runs/results/metaworld_gripper_probes2}
  broadcast=model_size.decoder_latent_broadcast=true
  probes=(
    "lam_1500 lam 1500 1e-3"
    "lam_broadcast lam 1500 1e-3 $broadcast"
    "dlam_1500 dlam 1500 1e-3 $si"
    "dlam_broadcast dlam 1500 1e-3 $si $broadcast"
  )
  links=(lam_1500=runs/results/metaworld_gripper/seed0/lam
    dlam_1500=runs/results/metaworld_gripper_si/seed0/dlam)
  ;;
3)
  out=${OUT:-runs/results/metaworld_gripper_noisy_probes}
  video=runs/results/metaworld_gripper_noisy/data
  norm=model_size.decoder_latent_norm=true
  probes=(
    "lam lam 1500 1e-3 $si"
    "dlam dlam 1500 1e-3 $si"
    "dlam_seed1 dlam 1500 1e-3 $si trainer.seed=1"
    "dlam_prior0 dlam 1500 1e-3 $si model.prior_coef=0"
    "dlam_latent_norm dlam 1500 1e-3 $si $norm"
    "dlam_latent_norm_seed1 dlam 1500 1e-3 $si $norm trainer.seed=1"
    "dlam_latent_norm_seed2 dlam 1500 1e-3 $si $norm trainer.seed=2"
    "dlam_latent_norm_3000 dlam 3000 1e-3 $si $norm"
    "dlam_latent_norm_relation_warmup dlam 1500 1e-3 $si $norm model.relation_warmup_steps=750"
  )
  links=(lam=runs/results/metaworld_gripper_noisy/seed0/lam
    dlam=runs/results/metaworld_gripper_noisy/seed0/dlam)
  ;;
*)
  echo "ROUND must be 1, 2 or 3, got $round" >&2
  exit 2
  ;;
esac
data=${DATA:-$video}
train=(data=metaworld data.path="$data" sampler.gaps=10 model_size.fusion=early
  trainer.batch_size=16 optim.warmup_steps=40)
evaluation=(data_path="$data" camera=gripperPOV gap=10 num_windows=128 precision=auto)
run_info "$out" seed="$seed" probes="$(printf '%s; ' "${probes[@]}")" pretrain="${train[*]}" \
  evaluate="${evaluation[*]}"
names=() ckpts=()
for line in "${probes[@]}"; do
  read -r name variant steps lr overrides <<<"$line"
  names+=("$name") ckpts+=("$out/seed$seed/$name")
  [ -n "${PROBES:-}" ] && [[ " $PROBES " != *" $name "* ]] && continue
  # shellcheck disable=SC2086  # overrides: several words
  pretrain_or_reuse "$name" "$out/seed$seed/$name" "$variant" trainer.steps="$steps" \
    optim.lr="$lr" $overrides
done
[ -n "${PROBES:-}" ] && exit 0
timed "$out/seed$seed/compare" "$py" -m dlam.recipes.compare \
  checkpoints="[$(IFS=,; echo "${ckpts[*]}")]" names="[$(IFS=,; echo "${names[*]}")]" \
  "${evaluation[@]}" plots=false out_dir="$out/seed$seed/compare"
