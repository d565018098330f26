# Policy evaluation: python -m dlam.recipes.evaluate_policy checkpoint=<policy run or checkpoint>
checkpoint: ???
protocol: alam            # alam | lerobot | default (dlam.eval.policy_protocol.POLICY_PROTOCOLS)
suite: mt50               # mt50 | mt10; ignored when tasks is set
tasks: null               # e.g. [reach, door-open]
episodes_per_task: null   # null: the protocol's (10)
max_episode_steps: null   # null: the env preset's
replan_every: null        # null: the protocol's, else the policy's own
num_videos: 3
num_workers: 1           # episodes in parallel worker processes (1: in this process)
episode_timeout_s: 600   # a worker episode running longer is killed and counted a failure
precision: bf16          # bf16 (autocast) | fp32: the actor's passes
compile: false           # torch.compile the actor for inference in every worker (python -m dlam.bench policy)
num_threads: null
progress: true
output_dir: runs/evaluate_policy/${protocol}-${suite}

hydra:
  run:
    dir: ${output_dir}
  job:
    chdir: false
