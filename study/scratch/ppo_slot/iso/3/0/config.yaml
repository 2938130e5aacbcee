settings:
  algo: ppo
  scenario: iso
  agents: 3
  steps: 10000000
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
    n_steps: 64
    n_epochs: 5
    batch_size: 2048
    policy_kwargs:
      net_arch:
      - 128
      - 128
    learning_rate: 0.0003
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
  eval:
    every: 100000
    n_states: 200
    seed: 31415
  aids:
    bonus:
      receive: 0.25
      passed: 0.25
      deliver: 1.0
      share: null
      episodes: 3140
      credit: team
    curriculum:
      share: null
      episodes: 4690
      start: 0.5
      end: 2.0
  warm_start: null
framework: sb3
sources:
  defaults:
  - defaults.yaml ppo.base
  - defaults.yaml ppo.iso.3-5
  set_by:
    action_type: defaults.yaml ppo.base
    hyperparams.n_steps: defaults.yaml ppo.iso.3-5
    hyperparams.n_epochs: defaults.yaml ppo.iso.3-5
    hyperparams.batch_size: defaults.yaml ppo.iso.3-5
    hyperparams.policy_kwargs.net_arch: defaults.yaml ppo.iso.3-5
    critic: defaults.yaml ppo.iso.3-5
    observation: defaults.yaml ppo.iso.3-5
    n_games: defaults.yaml ppo.iso.3-5
    hyperparams.learning_rate: --set hyperparams.learning_rate=0.0003
    hyperparams.gae_lambda: defaults.yaml ppo.iso.3-5
    hyperparams.clip_range: defaults.yaml ppo.iso.3-5
    hyperparams.ent_coef: defaults.yaml ppo.iso.3-5
    aids.bonus.receive: defaults.yaml ppo.iso.3-5
    aids.bonus.passed: defaults.yaml ppo.iso.3-5
    aids.bonus.deliver: defaults.yaml ppo.iso.3-5
    aids.bonus.share: --set aids.bonus.share=null
    aids.curriculum.share: --set aids.curriculum.share=null
    aids.curriculum.start: defaults.yaml ppo.iso.3-5
    aids.curriculum.end: defaults.yaml ppo.iso.3-5
    eval.every: defaults.yaml ppo.iso.3-5
    checkpoint_every: defaults.yaml ppo.iso.3-5
    view: command line
    aids.bonus.episodes: --set aids.bonus.episodes=3140
    aids.curriculum.episodes: --set aids.curriculum.episodes=4690
command:
- relay-train
- --algo
- ppo
- --view
- slot
- --scenario
- iso
- --agents
- '3'
- --steps
- '10000000'
- --seed
- '0'
- --out
- /tmp/probe_eplr
- --set
- aids.bonus.share=null
- aids.bonus.episodes=3140
- aids.curriculum.share=null
- aids.curriculum.episodes=4690
- hyperparams.learning_rate=0.0003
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
resumes:
- command:
  - relay-train
  - --algo
  - ppo
  - --view
  - slot
  - --resume
  - --out
  - /tmp/probe_eplr
  - --steps
  - '10000000'
  - --no-progress
  steps: 10000000
  device: cpu
recipe:
  label: from scratch
  warm_start: null
  fine_tune: {}
tb_steps_per_game_step: 1
warm_start: null
