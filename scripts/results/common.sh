# Shared by the docs/RESULTS.md experiment scripts (sourced, not run).
#   run_info OUT KEY=VALUE...  writes OUT/run_info.json: commit, CPU, threads, torch, the precision
#                              that precision=auto chooses here, the settings
#   timed DIR CMD...           runs CMD unless DIR/done exists; DIR/wall_s gets its wall time
#   synthetic_protocol STEPS FUSION   sets the arrays synthetic_train and synthetic_evaluation:
#                              the synthetic benchmark's pretraining and evaluation overrides
#   pretrain_run DIR VARIANT OVERRIDE...  pretrains VARIANT into DIR on the array train with
#                              seed $seed and OVERRIDE... (one thread, a checkpoint every 250
#                              steps unless OVERRIDE says otherwise; resumable, skipped if done)
#   reuse_run DIR SOURCE VARIANT OVERRIDE...  links DIR to the finished run SOURCE instead of
#                              pretraining it, once SOURCE's saved config is checked to equal the
#                              one pretrain_run DIR VARIANT OVERRIDE... would use (output_dir aside)
#   pretrain_or_reuse KEY DIR VARIANT OVERRIDE...  reuse_run DIR SOURCE VARIANT OVERRIDE... when
#                              the array links holds KEY=SOURCE, else pretrain_run DIR VARIANT ...
#   pretrain_and_compare       pretrains every VARIANTS on the arrays train / evaluation into
#                              $out/seed$seed/<variant> (one seed, one thread each; REUSE="seed0/dlam=DIR"
#                              links that run to an identical finished run DIR), then compares
#                              them in $out/seed$seed/compare (the simulator benchmarks' loop;
#                              PRETRAIN_ONLY=1 stops before the comparison, for a second job that
#                              pretrains other VARIANTS of the same benchmark next to this one)
#   train_and_evaluate_policies  for every POLICIES (action_only, or a variant whose encoder is
#                              $pre/seed$seed/<variant>): labels $data with that encoder, trains
#                              a policy on the array policy_train into $trained_root/seed$seed/
#                              <policy> and evaluates it with the array policy_evaluation (WORKERS
#                              processes) into $policy_out/seed$seed/<policy>/eval (policy_out
#                              defaults to $out, trained_root to policy_out: a trained_root whose
#                              policies are done re-evaluates them under another protocol)
VARIANTS=${VARIANTS:-"lam alam dlam_no_relations dlam_mean_only dlam_rho0 dlam"}
py=${PYTHON:-.venv/bin/python}
export OMP_NUM_THREADS=1 PYTHONUNBUFFERED=1

run_info() {
  local out=$1
  shift
  mkdir -p "$out"
  "$py" - "$out/run_info.json" "$@" <<'PY'
import json, os, platform, subprocess, sys, time
import torch
from dlam.precision import resolve_precision
def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True).stdout.strip()
    except OSError:
        return None
cpu = sh("lscpu | sed -n 's/^Model name: *//p'") or platform.processor()
info = {
    "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    "commit": sh("git rev-parse --short HEAD"),
    "dirty": bool(sh("git status --porcelain --untracked-files=no")),
    "hardware": f"{cpu}, {os.cpu_count()} cores, no GPU" if not torch.cuda.is_available()
    else f"{torch.cuda.get_device_name()}, {cpu}",
    "threads": int(os.environ.get("OMP_NUM_THREADS", 0)) or torch.get_num_threads(),
    "torch": torch.__version__,
    # what precision=auto (every recipe's default) chooses on this machine, and why
    "precision": resolve_precision(
        "auto", "cuda" if torch.cuda.is_available() else "cpu", announce=False
    ).describe(),
    "settings": dict(a.split("=", 1) for a in sys.argv[2:]),
}
json.dump(info, open(sys.argv[1], "w"), indent=2)
PY
}

timed() {
  local dir=$1
  shift
  [ -e "$dir/done" ] && return 0
  mkdir -p "$dir"
  local start
  start=$(date +%s)
  "$@"
  echo $(($(date +%s) - start)) >"$dir/wall_s"
  touch "$dir/done"
}

synthetic_protocol() {
  synthetic_train=(data=synthetic data.video=translation data.gap=4 model_size.fusion="$2"
    trainer.steps="$1" trainer.batch_size=16 optim.lr=1e-3 optim.warmup_steps=40)
  synthetic_evaluation=(synthetic=true synthetic_data.video=translation gap=4 num_windows=128
    precision=auto)
}

# sets the array pretrain_overrides: pretrain_run's command line for DIR VARIANT OVERRIDE...
set_pretrain_overrides() {
  local dir=$1 variant=$2
  shift 2
  pretrain_overrides=(model="$variant" "${train[@]}" trainer.seed="$seed" trainer.num_threads=1
    trainer.checkpoint_every=250 trainer.log_every=50 trainer.progress=false "$@"
    output_dir="$dir" resume=true)
}

pretrain_run() {
  set_pretrain_overrides "$@"
  timed "$1" "$py" -m dlam.recipes.pretrain "${pretrain_overrides[@]}"
}

reuse_run() {
  local dir=$1 source=$2
  shift 2
  [ -e "$dir" ] && return 0
  [ -e "$source/done" ] || { echo "reuse_run: $source is not a finished run" >&2; return 1; }
  set_pretrain_overrides "$dir" "$@"
  local tmp override groups=() same=true
  tmp=$(mktemp -d)
  # the same choices without value overrides (dotted keys): the defaults of later-added fields
  for override in "${pretrain_overrides[@]}"; do
    [[ ${override%%=*} == *.* ]] || groups+=("$override")
  done
  "$py" -m dlam.recipes.pretrain "${pretrain_overrides[@]}" --cfg job >"$tmp/wanted.yaml" &&
    "$py" -m dlam.recipes.pretrain "${groups[@]}" --cfg job >"$tmp/defaults.yaml" &&
    "$py" scripts/results/same_config.py "$tmp/wanted.yaml" "$source/.hydra/config.yaml" \
      "$tmp/defaults.yaml" || same=false
  rm -rf "$tmp"
  if [ "$same" = false ]; then
    echo "reuse_run: $source was trained with another config than $dir would be" >&2
    return 1
  fi
  mkdir -p "$(dirname "$dir")"
  ln -s "$(realpath "$source")" "$dir"
}

pretrain_or_reuse() {
  local key=$1 source
  shift
  source=$(printf '%s\n' "${links[@]}" | sed -n "s|^$key=||p")
  if [ -n "$source" ]; then
    reuse_run "$1" "$source" "${@:2}"
  else
    pretrain_run "$@"
  fi
}

pretrain_and_compare() {
  local ckpts=() variant dir list links
  read -ra links <<<"${REUSE:-}"
  for variant in $VARIANTS; do
    dir=$out/seed$seed/$variant
    pretrain_or_reuse "seed$seed/$variant" "$dir" "$variant"
    ckpts+=("$dir")
  done
  [ -n "${PRETRAIN_ONLY:-}" ] && return 0
  list=$(IFS=,; echo "${ckpts[*]}")
  timed "$out/seed$seed/compare" "$py" -m dlam.recipes.compare checkpoints="[$list]" \
    names="[$(echo "$VARIANTS" | tr ' ' ',')]" "${evaluation[@]}" plots=true \
    out_dir="$out/seed$seed/compare"
}

train_and_evaluate_policies() {
  local policy dir trained labels latent root=${policy_out:-$out}
  local from=${trained_root:-$root}
  for policy in $policies; do
    dir=$root/seed$seed/$policy
    trained=$from/seed$seed/$policy
    if [ "$policy" = action_only ]; then
      latent=(policy=action_only)
    else
      # labels of this encoder, computed once next to the policy runs
      labels=$from/labels/$policy
      timed "$labels" "$py" -m dlam.recipes.label checkpoint="$pre/seed$seed/$policy" \
        data_path="$data" out_path="$labels/latents" num_threads=1 progress=false
      latent=(policy=dlam policy.name="$policy" labels_path="$labels/latents")
    fi
    timed "$trained" "$py" -m dlam.recipes.train_policy "${latent[@]}" "${policy_train[@]}" \
      trainer.seed="$seed" trainer.num_threads=1 trainer.checkpoint_every=500 \
      trainer.progress=false output_dir="$trained" resume=true
    timed "$dir/eval" "$py" -m dlam.recipes.evaluate_policy checkpoint="$trained" \
      "${policy_evaluation[@]}" num_workers="${WORKERS:-2}" num_threads=1 progress=false \
      num_videos=1 output_dir="$dir/eval"
  done
}
