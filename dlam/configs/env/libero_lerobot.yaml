# LeRobot LIBERO protocol: 256 px frames, step limits 280 / 280 / 300 / 520 / 400, 10 episodes
# per task (an evaluation setting). The one source of dlam.envs.LIBERO_PRESETS["lerobot"].
_target_: dlam.envs.make_libero_env
suite: libero_spatial
task_id: 0
cameras: [agentview, robot0_eye_in_hand]
render_size: 256
resolution: 256
max_episode_steps: {libero_spatial: 280, libero_object: 280, libero_goal: 300, libero_10: 520, libero_90: 400}
num_steps_wait: 10
seed: 7
init_state_mode: cycle
init_state_id: 0
shadows: true
reflections: true
hard_reset: true
