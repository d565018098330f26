# LIBERO scripted-expert rollouts (action-labelled robot video; needs the libero extra): the
# pick-and-place expert (dlam.envs.LiberoPickPlaceExpert) on LIBERO-Object or LIBERO-Spatial.
# Tasks are named "<suite>/<task_id>"; each episode stores its task's language instruction.
# Episode e of a task starts from its fixed init state e % 50 (init_states: fixed) or from a
# placement LIBERO samples from the task's BDDL regions with the episode's seed (sampled: policy
# demonstrations that leave the 50 evaluation init states unseen). Every episode is kept, its outcome
# in the episode table (success); LIBERO ends an episode at its first success.
source: libero
path: data/libero_object
suite: libero_object      # libero_object or libero_spatial (the suites with an expert)
task_ids: null            # null: all 10 tasks; or a list of task ids
episodes_per_task: 10
env_preset: default       # dlam.envs.LIBERO_PRESETS: render switches, wait, step limits (openpi:
                          # the openpi evaluation's shadows and reflections); recorded in metadata
preset: null              # former name of env_preset (data.preset=openpi still works)
init_states: fixed        # fixed | sampled
action_noise_std: 0.0     # Gaussian noise on the expert's actions: one std, or 7 (position (5 cm
                          # per unit), rotation, gripper), e.g. [0.1,0.1,0.1,0,0,0,0]
action_noise_hold_steps: 1   # steps each noise draw is held (1: white noise)
max_episode_steps: null   # null: the preset's limit for the suite (default: object 280, spatial 220)
cameras: [agentview, robot0_eye_in_hand]
resolution: 64
render_size: null         # null: render at resolution; e.g. 128 renders larger and resizes
seed: 10
fps: 20                   # one frame per control step (20 Hz)
heldout_fraction: 0.1
split_seed: 0
