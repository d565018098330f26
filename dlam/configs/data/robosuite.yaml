# robosuite scripted-expert rollouts (action-labelled robot video; needs the libero extra).
# Each task stores a fixed instruction (dlam.envs.ROBOSUITE_INSTRUCTIONS: robosuite tasks have no
# language). Every episode is kept, its outcome in the episode table (success).
source: robosuite
path: data/robosuite
tasks: [Lift, Stack, PickPlaceCan]   # the tasks with a scripted expert
episodes_per_task: 10
max_episode_steps: null   # null: per task 150 / 250 / 300 (2-3x the experts' steps to success)
terminate_on_success: true
cameras: [agentview, robot0_eye_in_hand]
resolution: 64
seed: 10
fps: 20                   # one frame per control step (robosuite's 20 Hz)
heldout_fraction: 0.1
split_seed: 0
