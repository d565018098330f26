# Policy evaluation: python -m dlam.recipes.evaluate_policy checkpoint=<policy run or checkpoint>
# benchmark=metaworld (default: MT50/MT10 tiers, Table 1) | libero (LIBERO suites, Table 2); the
# benchmark group sets protocol, what to evaluate and output_dir (configs/benchmark/*.yaml).
# The name picks the benchmark class (dlam.eval.POLICY_BENCHMARKS); every benchmark runs through
# one skeleton (dlam.eval.run_policy_benchmark) with the options below.
defaults:
  - _self_
  - benchmark: metaworld

checkpoint: ???
max_episode_steps: null   # null: the env preset's (LIBERO: per suite)
replan_every: null        # null: the protocol's, else the policy's own
num_videos: 3
num_workers: 1           # episode worker processes (in this process: MetaWorld 1, LIBERO 0)
episode_timeout_s: 600   # a worker episode running longer is killed and counted a failure
precision: auto          # auto (bf16 autocast where native, else fp32) | bf16 | fp32: the actor's passes
compile: false           # torch.compile the actor for inference in every worker (python -m dlam.bench policy)
num_threads: null
progress: true
# The checkpoint records how its data were rendered (camera poses, fovy, flips, resolution,
# shadows / reflections / render size); an evaluation env that renders otherwise, or a
# checkpoint without that record, is refused listing each difference. true: warn, evaluate and
# record the differences in results.json["render"].
allow_render_mismatch: false

hydra:
  run:
    dir: ${output_dir}
  job:
    chdir: false
