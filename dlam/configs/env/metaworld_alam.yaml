# ALAM release protocol (the DLAM paper's comparison): 50 tasks x 10 episodes, 200 max steps,
# seed 10, one third-person corner2 camera moved to the release's position, action horizon 5
# replanned every 5 steps (the last two are evaluation settings, not env settings).
# Episode success = info["success"] at any step. The resolution is not fixed by the protocol.
# The one source of dlam.envs.METAWORLD_PRESETS["alam"].
_target_: dlam.envs.make_metaworld_env
task: reach
cameras: [corner2]
resolution: 64
max_episode_steps: 200
seed: 10
terminate_on_success: false
camera_positions:
  corner2: [0.75, 0.075, 0.7]
