settings:
  algo: ppo
  scenario: iso
  agents: 1
  steps: 1500000
  seed: 2
  view: slot
  critic: local
  action_type: discrete
  observation: local
  n_games: 64
  horizon_factor: 1.0
  checkpoint_every: 50000
  threads: 1
  device: cpu
  hyperparams:
    n_steps: 64
    n_epochs: 4
    batch_size: 1024
    policy_kwargs:
      net_arch:
      - 128
      - 128
    learning_rate: 0.0003
    ent_coef: 0.01
  eval:
    every: 50000
    n_states: 200
    seed: 31415
  aids:
    bonus: null
    curriculum: null
  warm_start: null
framework: sb3
sources:
  defaults:
  - defaults.yaml ppo.base
  - defaults.yaml ppo.iso.1
  set_by:
    action_type: defaults.yaml ppo.base
    hyperparams.n_steps: defaults.yaml ppo.base
    hyperparams.n_epochs: defaults.yaml ppo.base
    hyperparams.batch_size: defaults.yaml ppo.base
    hyperparams.policy_kwargs.net_arch: defaults.yaml ppo.iso.1
    hyperparams.learning_rate: defaults.yaml ppo.iso.1
    hyperparams.ent_coef: defaults.yaml ppo.iso.1
    eval.every: defaults.yaml ppo.iso.1
    checkpoint_every: defaults.yaml ppo.iso.1
    view: command line
command:
- relay-train
- --algo
- ppo
- --scenario
- iso
- --agents
- '1'
- --steps
- '1500000'
- --seed
- '2'
- --out
- /work/main/study/scratch/ppo_slot/iso/1/2
- --view
- slot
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
