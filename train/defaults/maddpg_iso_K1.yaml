comment: >-
  MADDPG (BenchMARL), isotropic, K = 1, from scratch (issue 17; docs/probes.md, probes D1-D6).
  relay-train's MADDPG defaults (the paper's MADDPG view, 60 games, 6,000 frames per batch,
  lr 3e-4, 128 x 128, exploration noise 0.8 -> 0.01 over the first third) with: 250 updates of
  batch 512 per batch (the 128,000 samples per batch of BenchMARL's 1,000 x 128 in a quarter of
  the updates, 4 times the frames/s), the training aids of docs/game.md (exchange
  bonus for the first third, curriculum over the first half), and a replay memory of 30,000
  frames (5 batches), so the bonus era's transitions, whose rewards include the bonus, leave the
  memory soon after the bonus ends. With the 300,000-frame memory the critic kept valuing the
  bonus and the policy collapsed after the bonus ended (probe D3).
  Measured (probe D5, --steps 150000, 3.1 min): 94.7 % success, V 0.806 against the baseline's
  0.886 on 300 held-out states. CAVEAT: over 300,000 frames (probe D6) the same settings
  reached 100 % at 120,000 frames (best model: V 0.824) and then collapsed to 6 % once the aids
  had ended (the critic's values ran away), so use --steps 150000 or the run's best_model.pt.
  Not in the defaults table for that reason:
  relay-train --algo maddpg --scenario iso --agents 1 --steps 150000 --seed 0 --out RUN
  --hyperparams train/defaults/maddpg_iso_K1.yaml
algo: maddpg
action_type: continuous
observation: maddpg
n_games: 60
hyperparams:
  frames_per_batch: 6000
  experiment:
    lr: 0.0003
    off_policy_n_optimizer_steps: 250
    off_policy_train_batch_size: 512
    off_policy_memory_size: 30000
  model:
    num_cells: [128, 128]
aids:
  bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: 0.3333333333333333}
  curriculum: {share: 0.5, start: 0.5, end: 2.0}
eval: {every: 30000, n_states: 200, seed: 31415}
