# UniVLA LIBERO protocol: as openpi but longer step limits (240 / 300 / 320 / 550; UniVLA gives
# none for libero_90, so that suite raises).
# The one source of dlam.envs.LIBERO_PRESETS["univla"].
_target_: dlam.envs.make_libero_env
suite: libero_spatial
task_id: 0
cameras: [agentview, robot0_eye_in_hand]
render_size: 256
resolution: 224
max_episode_steps: {libero_spatial: 240, libero_object: 300, libero_goal: 320, libero_10: 550}
num_steps_wait: 10
seed: 7
init_state_mode: cycle
init_state_id: 0
shadows: true
reflections: true
hard_reset: true
