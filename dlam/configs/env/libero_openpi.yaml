# openpi / OpenVLA LIBERO protocol: render 256, rotate 180 degrees, resize 224; the first 10
# steps send the dummy action [0]*6 + [-1] (not counted in the step limit); per-suite step
# limits; seed 7. 50 trials per task, one per fixed init state (init_state_mode: cycle walks
# them in order), replan every 5 steps: evaluation settings, not env settings.
# robosuite's own rendering (shadows, reflections, hard resets) as in the original evaluation.
# The one source of dlam.envs.LIBERO_PRESETS["openpi"].
_target_: dlam.envs.make_libero_env
suite: libero_spatial
task_id: 0
cameras: [agentview, robot0_eye_in_hand]
render_size: 256
resolution: 224
max_episode_steps: {libero_spatial: 220, libero_object: 280, libero_goal: 300, libero_10: 520, libero_90: 400}
num_steps_wait: 10
seed: 7
init_state_mode: cycle
init_state_id: 0
shadows: true
reflections: true
hard_reset: true
