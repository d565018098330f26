# @package _global_
# LIBERO suites from their fixed init states: per-task success, suite means and their average
# (Table 2 layout: Spatial / Object / Goal / Long). Needs the libero extra.
# Trials run in worker processes: num_workers >= 1 processes (a crashed or hung simulator costs
# only its trial, recorded as a failure); num_workers=0 runs them in this process.
# dlam.eval.LiberoBenchmark.from_config reads these keys (and max_episode_steps, replan_every).
benchmark: libero
protocol: openpi          # openpi | univla | lerobot (dlam.eval.libero_protocol.LIBERO_POLICY_PROTOCOLS)
suites: [libero_spatial, libero_object, libero_goal, libero_10]
trials: reduced           # reduced (3 per task, ~2-3 h on 2 cores) | full (the protocol's: 50) | a count
task_ids: null            # null: every task of each suite; or e.g. [0, 1]
env_overrides: null       # make_libero_env arguments replacing the preset's, e.g. "env_overrides={shadows: false}"
output_dir: runs/evaluate_policy/libero-${protocol}-${trials}
