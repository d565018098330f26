# The training loop of pretraining and policy training (fields of dlam.training.TrainerConfig).
steps: 20000
batch_size: 32          # global (triplets or action chunks): split evenly over torchrun processes
precision: auto         # auto (bf16 autocast where the device multiplies bf16 natively, else fp32) | bf16 | fp32
grad_clip: 1.0          # max global grad norm; null or 0 disables clipping
checkpoint_every: 1000
keep_checkpoints: null  # keep every periodic checkpoint
log_every: 50
seed: 0
device: auto            # auto | cpu | cuda | cuda:N
compile: false
num_threads: null       # intra-op CPU threads per process
nan_check_every: 1      # NaN/Inf guard cadence (a host sync per check on GPU)
stop_after: null        # debug: leave after this step without the final checkpoint, as if killed
progress: true
# Pretraining's watch (dlam.training.watch): every eval_every steps, decode a fixed held-out batch
# of eval_windows triplets with the true z, z = 0 and another window's z; log the reconstruction grid
# and the PSNR gaps (watch/*), and warn "latent not used" after eval_patience evaluations in a row
# whose z-vs-z=0 gap is under eval_min_gap_db. Policy training has no watch and ignores these.
eval_every: 500         # 0: off
eval_windows: 4
eval_min_gap_db: 0.5
eval_patience: 3
