# MetaWorld MT50 task env for data collection (dlam.envs.make_metaworld_env).
# The one source of dlam.envs.METAWORLD_PRESETS["default"] (read without _target_ and task).
# Override the task on the command line: env.task=drawer-open
_target_: dlam.envs.make_metaworld_env
task: reach
cameras: [corner2, gripperPOV]
resolution: 64
max_episode_steps: 200
seed: 0
terminate_on_success: false
