# LeRobot protocol: corner2 camera (flipped on both axes, as every corner camera here),
# 10 episodes per task (evaluation setting), episode length 400, termination on success.
# The one source of dlam.envs.METAWORLD_PRESETS["lerobot"].
_target_: dlam.envs.make_metaworld_env
task: reach
cameras: [corner2]
resolution: 64
max_episode_steps: 400
seed: 0
terminate_on_success: true
