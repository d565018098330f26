# MetaWorld MT50 task env for data collection (dlam.envs.make_metaworld_env).
# Mirrors dlam.envs.METAWORLD_PRESETS["default"]; tests check that the two agree.
# Override the task on the command line: env.task=drawer-open
_target_: dlam.envs.make_metaworld_env
task: reach
cameras: [corner2, gripperPOV]
resolution: 64
max_episode_steps: 200
seed: 0
terminate_on_success: false
