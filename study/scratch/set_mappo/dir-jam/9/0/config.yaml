settings:
  algo: set-mappo
  scenario: dir-jam
  agents: 9
  steps: 11000000
  seed: 0
  view: slot
  critic: local
  action_type: discrete
  observation: local
  n_games: 64
  horizon_factor: 1.0
  checkpoint_every: 100000
  threads: 1
  device: cpu
  hyperparams:
    stage_steps: 50000
    stage_grow: 4
    stage_agents:
    - 1
    - 2
    - 3
    - 4
    - 5
    - 6
    - 7
    - 8
    - 9
    eval_agents:
    - 12
    - 15
    - 20
  eval:
    every: 1000000
    n_states: 200
    seed: 31415
  aids:
    bonus:
      receive: 0.25
      passed: 0.25
      deliver: 1.0
      share: null
      episodes: 150
      credit: team
    curriculum:
      share: null
      episodes: 250
      start: 0.5
      end: 2.0
  warm_start: null
framework: set
sources:
  defaults:
  - defaults.yaml set-mappo.base
  - defaults.yaml set-mappo.dir-jam.1-9
  set_by:
    action_type: defaults.yaml set-mappo.base
    hyperparams.stage_steps: defaults.yaml set-mappo.base
    aids.bonus.receive: defaults.yaml set-mappo.base
    aids.bonus.passed: defaults.yaml set-mappo.base
    aids.bonus.deliver: defaults.yaml set-mappo.base
    aids.bonus.share: defaults.yaml set-mappo.base
    aids.bonus.episodes: defaults.yaml set-mappo.base
    aids.curriculum.share: defaults.yaml set-mappo.base
    aids.curriculum.episodes: defaults.yaml set-mappo.base
    aids.curriculum.start: defaults.yaml set-mappo.base
    aids.curriculum.end: defaults.yaml set-mappo.base
    hyperparams.stage_grow: defaults.yaml set-mappo.dir-jam.1-9
    hyperparams.stage_agents: --set hyperparams.stage_agents=[1,2,3,4,5,6,7,8,9]
    hyperparams.eval_agents: --set hyperparams.eval_agents=[12,15,20]
    eval.every: --set eval.every=1000000
command:
- relay-train
- --algo
- set-mappo
- --scenario
- dir-jam
- --agents
- '9'
- --steps
- '11000000'
- --seed
- '0'
- --out
- /work/main/study/scratch/set_mappo/dir-jam/9/0
- --set
- hyperparams.stage_agents=[1,2,3,4,5,6,7,8,9]
- hyperparams.eval_agents=[12,15,20]
- eval.every=1000000
- --no-progress
versions:
  python: 3.11.7
  relay-gym: 0.1.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  rl_zoo3: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
  gymnasium: 1.4.0
  torchrl: 0.11.1
  benchmarl: 1.5.2
resumes: []
recipe:
  label: from scratch
  warm_start: null
  fine_tune: {}
tb_steps_per_game_step: 1
warm_start: null
