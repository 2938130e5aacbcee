# The paper's whole grid for cluster users: every relay-train algorithm x the 4 scenarios x
# K = 1..9 x 5 seeds = 1,440 cells, each evaluated with the baseline on the paper's 10,000 fixed
# states per K. Run it with a shared filesystem (docs/cluster.md):
#   relay-sweep train/grids/paper_full.yaml --backend ray --address HEAD:6379 --cpus-per-run 2
# then: relay-sweep report runs/paper_full
description: >-
  Every algorithm on the paper's grid. MAPPO, MADDPG, IPPO and MASAC (BenchMARL / TorchRL) get
  the paper's 9,000,000 frames (docs/paper.md) and its training aids (train/aids_paper.yaml); the SB3
  on-policy learners (PPO, A2C on the slot view) 9,000,000 game steps; the SB3 off-policy
  learners (SAC, TD3), an order of magnitude slower per step, 1,000,000.
cost: >-
  Estimated from the README's throughput tables (frames per CPU-second of one idle core:
  MAPPO/IPPO about 8,000 averaged over K = 1..9, MADDPG/MASAC about 3,000, SB3 PPO/A2C about
  5,000 game steps per CPU-second, SAC/TD3 about 700): per run about 0.3 CPU-hours (MAPPO,
  IPPO), 0.8 (MADDPG, MASAC), 0.5 (PPO, A2C), 0.4 (SAC, TD3), plus about 1.5 CPU-minutes of
  evaluation (10,000 states, the model and the baseline). 180 runs per algorithm: about 56 + 56
  + 150 + 150 + 90 + 90 + 72 + 72 + 36 (evaluation) = 770 CPU-hours in all, about 12 hours on
  64 cores. The K = 9 cells are the slowest (2 to 3 times the K = 3 ones). Not run here.
out: runs/paper_full
# MAPPO and IPPO with --defaults base: the base entry and train/aids_paper.yaml's aids in every
# cell (their tuned entries add the aids at some K only)
algorithms: [{algo: mappo, defaults: base}, maddpg, {algo: ippo, defaults: base}, masac, ppo, a2c,
             sac, td3]
scenarios: [iso, iso-jam, dir, dir-jam]
agents: [1, 2, 3, 4, 5, 6, 7, 8, 9]
seeds: [0, 1, 2, 3, 4]
steps:
  mappo: 9000000
  maddpg: 9000000
  ippo: 9000000
  masac: 9000000
  ppo: 9000000
  a2c: 9000000
  sac: 1000000
  td3: 1000000
hyperparams:
  mappo: ../aids_paper.yaml
  maddpg: ../aids_paper.yaml
  ippo: ../aids_paper.yaml
  masac: ../aids_paper.yaml
eval:
  n_states: 10000
  seed: 20250101
