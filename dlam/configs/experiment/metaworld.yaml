name: metaworld
kind: pretrain
title: "MetaWorld MT50 scripted-expert video"
description: >-
  All 50 MT50 tasks, scripted experts, corner2 camera, 64 px, frame gap k = 10; held-out windows
  come from held-out episodes. Made by `scripts/results/metaworld.sh`.
comparison: true
script: scripts/results/metaworld.sh
