# The paper's scaling study from scratch (no imitation at any stage): MAPPO in the four
# scenarios at K = 1, 3, 5, 7, 9, each cell evaluated beside the baseline on the first 1,000
# fixed states. Its finished cells are committed under study/scratch, so a later session's
# relay-sweep skips them and relay-sweep report rebuilds the tables from what has landed:
#   relay-sweep train/grids/scratch_study.yaml --max-concurrent 2
#   relay-sweep report study/scratch
description: >-
  MAPPO from relay-train's defaults (the learner alone; the paper's aids counted in episodes
  of each game, relay_gym/training/conf/defaults.yaml mappo.*.1-9).
out: study/scratch
algorithms: [mappo]
scenarios: [iso, iso-jam, dir, dir-jam]
agents: [3]
seeds: [0]
steps: 4000000
eval:
  n_states: 1000
  seed: 20250101
