comment: >-
  MADDPG (BenchMARL), isotropic, K = 1 and 3, from scratch: the defaults table's maddpg.iso.1 and
  maddpg.iso.3 entries as a file over --defaults base (the paper's MADDPG view, 60 games, 6,000
  frames per batch, lr 3e-4, 128 x 128) with 250 updates of batch 512 per batch and the
  curriculum over the first half, no exchange bonus (docs/probes.md, D8 to D11). Checked by the
  probes helper (/work/notes/probes_results.md):
  relay-train --algo maddpg --scenario iso --agents 1 --steps 480000 --seed 0 --defaults base
  --hyperparams train/scratch/maddpg_iso.yaml --out RUN
algo: maddpg
hyperparams:
  experiment: {off_policy_n_optimizer_steps: 250}
aids:
  bonus: null
  curriculum: {share: 0.5, start: 0.5, end: 2.0}
eval: {every: 48000}
