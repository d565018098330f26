# @package _global_
# MetaWorld MT50 / MT10: per-task success, tier means and their macro average (Table 1 layout).
# dlam.eval.MetaWorldBenchmark.from_config reads these keys (and max_episode_steps, replan_every).
benchmark: metaworld
protocol: alam            # alam | lerobot | default (dlam.eval.policy_protocol.POLICY_PROTOCOLS)
suite: mt50               # mt50 | mt10; ignored when tasks is set
tasks: null               # e.g. [reach, door-open]
episodes_per_task: null   # null: the protocol's (10)
env_preset: null          # null: the protocol's env preset | alam | default | lerobot | trained
                          # (the preset the data were collected under, data.env_preset); the
                          # protocol's seed, episodes, step limit and re-planning stay
output_dir: runs/evaluate_policy/${protocol}-${suite}
