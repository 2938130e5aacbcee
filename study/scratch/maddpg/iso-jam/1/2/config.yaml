settings:
  algo: maddpg
  scenario: iso-jam
  agents: 1
  steps: 480000
  seed: 2
  view: slot
  critic: local
  action_type: continuous
  observation: maddpg
  n_games: 60
  horizon_factor: 1.0
  checkpoint_every: 100000
  threads: 1
  device: cpu
  hyperparams:
    frames_per_batch: 6000
    experiment:
      lr: 0.0003
      gamma: 0.99
      off_policy_n_optimizer_steps: 250
      off_policy_train_batch_size: 512
      off_policy_memory_size: 300000
    model:
      num_cells:
      - 128
      - 128
  eval:
    every: 48000
    n_states: 200
    seed: 31415
  aids:
    bonus: null
    curriculum:
      share: 0.5
      episodes: null
      start: 0.5
      end: 2.0
  warm_start: null
framework: benchmarl
sources:
  defaults:
  - defaults.yaml maddpg.base
  set_by:
    action_type: defaults.yaml maddpg.base
    observation: defaults.yaml maddpg.base
    n_games: defaults.yaml maddpg.base
    hyperparams.frames_per_batch: defaults.yaml maddpg.base
    hyperparams.experiment.lr: defaults.yaml maddpg.base
    hyperparams.experiment.gamma: defaults.yaml maddpg.base
    hyperparams.experiment.off_policy_n_optimizer_steps: --hyperparams /work/main/train/scratch/maddpg_iso.yaml
    hyperparams.experiment.off_policy_train_batch_size: defaults.yaml maddpg.base
    hyperparams.experiment.off_policy_memory_size: defaults.yaml maddpg.base
    hyperparams.model.num_cells: defaults.yaml maddpg.base
    aids.bonus: --hyperparams /work/main/train/scratch/maddpg_iso.yaml
    aids.curriculum.share: --hyperparams /work/main/train/scratch/maddpg_iso.yaml
    aids.curriculum.start: --hyperparams /work/main/train/scratch/maddpg_iso.yaml
    aids.curriculum.end: --hyperparams /work/main/train/scratch/maddpg_iso.yaml
    eval.every: --hyperparams /work/main/train/scratch/maddpg_iso.yaml
command:
- relay-train
- --algo
- maddpg
- --scenario
- iso-jam
- --agents
- '1'
- --steps
- '480000'
- --seed
- '2'
- --out
- /work/main/study/scratch/maddpg/iso-jam/1/2
- --hyperparams
- /work/main/train/scratch/maddpg_iso.yaml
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
