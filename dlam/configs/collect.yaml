# Build an episode dataset (python -m dlam.recipes.collect).
# The data group names the source and where the dataset goes (data.path); pretraining reads the
# same group. Rerunning resumes an interrupted run; a finished dataset is left alone unless
# overwrite=true.
defaults:
  - data: metaworld
  - _self_

resume: true
overwrite: false
progress: true

# The named preset of this run (preset=NAME on the command line: dlam.configs.presets).
preset:
  name: null
  departures: []
