# LIBERO task env for data collection (dlam.envs.make_libero_env); both cameras at 128 px with
# the fast render settings (no shadows, no reflections, soft resets). Needs the libero extra.
# The one source of dlam.envs.LIBERO_PRESETS["default"] (read without _target_, suite, task_id
# and init_state_id).
# Override the task on the command line: env.suite=libero_goal env.task_id=3
_target_: dlam.envs.make_libero_env
suite: libero_spatial
task_id: 0
cameras: [agentview, robot0_eye_in_hand]
render_size: 128
resolution: 128
max_episode_steps: {libero_spatial: 220, libero_object: 280, libero_goal: 300, libero_10: 520, libero_90: 400}
num_steps_wait: 10
seed: 7
init_state_mode: fixed
init_state_id: 0
shadows: false
reflections: false
hard_reset: false
