settings:
  algo: sac
  scenario: iso
  agents: 1
  steps: 30000
  seed: 2
  view: slot
  critic: local
  action_type: continuous
  observation: local
  n_games: 16
  horizon_factor: 1.0
  checkpoint_every: 10000
  threads: 1
  device: cpu
  hyperparams:
    learning_starts: 1000
    batch_size: 256
    train_freq: 1
    gradient_steps: 8
    buffer_size: 300000
    ent_coef: 0.005
    policy_kwargs:
      net_arch:
      - 64
      - 64
  eval:
    every: 10000
    n_states: 200
    seed: 31415
  aids:
    bonus: null
    curriculum: null
  warm_start: null
framework: sb3
sources:
  defaults:
  - defaults.yaml sac.base
  - defaults.yaml sac.iso.1
  set_by:
    action_type: defaults.yaml sac.base
    n_games: defaults.yaml sac.base
    hyperparams.learning_starts: defaults.yaml sac.base
    hyperparams.batch_size: defaults.yaml sac.base
    hyperparams.train_freq: defaults.yaml sac.base
    hyperparams.gradient_steps: defaults.yaml sac.iso.1
    hyperparams.buffer_size: defaults.yaml sac.base
    hyperparams.ent_coef: defaults.yaml sac.iso.1
    hyperparams.policy_kwargs.net_arch: defaults.yaml sac.iso.1
    eval.every: defaults.yaml sac.iso.1
    checkpoint_every: defaults.yaml sac.iso.1
command:
- relay-train
- --algo
- sac
- --scenario
- iso
- --agents
- '1'
- --steps
- '30000'
- --seed
- '2'
- --out
- /work/main/study/scratch/sac/iso/1/2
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
