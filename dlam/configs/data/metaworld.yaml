# MetaWorld MT50 scripted-expert rollouts (action-labelled robot video).
source: metaworld
path: data/metaworld_mt50
tasks: null               # null: all 50 MT50 tasks; or a list of v3 task names
episodes_per_task: 10
max_episode_steps: 200
terminate_on_success: false
cameras: [corner2, gripperPOV]
resolution: 64
action_noise_std: 0.0
action_noise_hold_steps: 1   # steps each noise draw is held (1: white noise)
seed: 10
fps: 80                   # MetaWorld steps at 80 Hz (frame_skip 5 x 2.5 ms)
heldout_fraction: 0.1
split_seed: 0
env_preset: default       # dlam.envs.METAWORLD_PRESETS whose render settings (camera poses) the
                          # envs use: alam moves corner2 as the alam evaluation protocol does
