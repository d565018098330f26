# robosuite task env (dlam.envs.make_robosuite_env): Lift, Stack, PickPlaceCan or Door with a
# Panda arm, both cameras at 128 px, fast render settings. Needs the libero extra.
# Override the task on the command line: env.task=Stack
_target_: dlam.envs.make_robosuite_env
task: Lift
cameras: [agentview, robot0_eye_in_hand]
resolution: 128
max_episode_steps: 200
terminate_on_success: false
seed: 0
shadows: false
reflections: false
hard_reset: false
