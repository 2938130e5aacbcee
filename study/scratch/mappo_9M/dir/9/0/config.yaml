settings:
  algo: mappo
  scenario: dir
  agents: 9
  steps: 9000000
  seed: 0
  view: slot
  critic: local
  action_type: discrete
  observation: local
  n_games: 120
  horizon_factor: 1.0
  checkpoint_every: 100000
  threads: 1
  device: cpu
  hyperparams:
    frames_per_batch: 6000
    experiment:
      lr: 0.0003
      gamma: 0.99
      on_policy_n_minibatch_iters: 4
      on_policy_minibatch_size: 1000
    algorithm:
      entropy_coef: 0.01
    model:
      num_cells:
      - 128
      - 128
  eval:
    every: 250000
    n_states: 200
    seed: 31415
  aids:
    bonus:
      receive: 0.25
      passed: 0.25
      deliver: 1.0
      share: null
      episodes: 417
      credit: team
    curriculum:
      share: null
      episodes: 417
      start: 0.5
      end: 2.0
  warm_start: null
framework: benchmarl
sources:
  defaults:
  - defaults.yaml mappo.base
  - defaults.yaml mappo.*.1-9
  - defaults.yaml mappo.dir.9
  set_by:
    action_type: defaults.yaml mappo.base
    observation: defaults.yaml mappo.base
    n_games: defaults.yaml mappo.base
    hyperparams.frames_per_batch: defaults.yaml mappo.base
    hyperparams.experiment.lr: defaults.yaml mappo.base
    hyperparams.experiment.gamma: defaults.yaml mappo.base
    hyperparams.experiment.on_policy_n_minibatch_iters: defaults.yaml mappo.base
    hyperparams.experiment.on_policy_minibatch_size: defaults.yaml mappo.base
    hyperparams.algorithm.entropy_coef: defaults.yaml mappo.base
    hyperparams.model.num_cells: defaults.yaml mappo.base
    aids.bonus.receive: defaults.yaml mappo.*.1-9
    aids.bonus.passed: defaults.yaml mappo.*.1-9
    aids.bonus.deliver: defaults.yaml mappo.*.1-9
    aids.bonus.share: defaults.yaml mappo.*.1-9
    aids.bonus.episodes: defaults.yaml mappo.dir.9
    aids.curriculum.share: defaults.yaml mappo.*.1-9
    aids.curriculum.episodes: defaults.yaml mappo.dir.9
    aids.curriculum.start: defaults.yaml mappo.*.1-9
    aids.curriculum.end: defaults.yaml mappo.*.1-9
    eval.every: defaults.yaml mappo.*.1-9
command:
- relay-train
- --algo
- mappo
- --scenario
- dir
- --agents
- '9'
- --steps
- '9000000'
- --seed
- '0'
- --out
- /work/main/study/scratch/mappo_9M/dir/9/0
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
