# Hydra entry of the BenchMARL route: python -m relay_gym.training.benchmarl_hydra \
#     algorithm=mappo task=relay/iso task.n_agents=5 experiment.max_n_frames=100000
# BenchMARL's own algorithm, experiment and model configs come from its package (searchpath);
# the relay tasks from this folder.
defaults:
  - experiment: base_experiment
  - algorithm: ???
  - task: ???
  - model: layers/mlp
  - model@critic_model: layers/mlp
  - _self_

hydra:
  searchpath:
    - pkg://benchmarl.conf

seed: 0
