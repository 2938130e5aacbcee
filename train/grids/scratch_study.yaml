# The paper's scaling study from scratch (no imitation at any stage), each cell evaluated
# beside the baseline on the first 1,000 fixed states. Its finished cells are committed under
# study/scratch (model, metadata, TensorBoard curve, evaluation; not the checkpoints), so a
# later session's relay-sweep skips them and the report is rebuilt from what has landed:
#   relay-sweep train/grids/scratch_study.yaml --max-concurrent 2
#   relay-sweep train/grids/scratch_study.yaml --only name=maddpg --only K=1,3   # some cells
#   relay-sweep report study/scratch
description: >-
  MAPPO in the four scenarios at K = 1, 3, 5, 7, 9 from relay-train's defaults (the learner
  alone: the paper's aids counted in episodes of each game, defaults.yaml mappo.*.1-9);
  MADDPG in iso at K = 1, 3, 5, 7, 9 and in iso-jam at K = 1, 3, 5 with
  train/scratch/maddpg_iso.yaml (the tuned iso K = 1 and 3 entries: 250 updates per batch,
  the curriculum without the bonus); SAC and PPO (slot view) in iso at K = 1, 3, 5 from their
  defaults. set_mappo: one team-size-invariant MAPPO policy per scenario (set-mappo's defaults,
  trained on K = 1..9), played at K = 1..9 and zero-shot at 12, 15, 20.
cost: >-
  MAPPO 1M game steps at K = 1, 4M at K = 3, 6M at K = 5, 7 and 9: 23M per scenario and
  seed, 92M per seed, twice the 45M game steps that a quarter of the paper's 20 runs x 9M frames would be;
  mappo_9M adds 9M for each of the 11 cells still short after them (99M per seed).
  set_mappo: 11M per scenario, 44M per seed for the whole MAPPO column (K = 1..9), within the
  45M.
  relay-sweep report's Cost table gives what each finished cell took.
out: study/scratch
algorithms:
  - mappo
  - name: mappo_9M                         # the MAPPO cells short of their bar after 1M-6M game
    algo: mappo                            # steps, trained again for the paper's 9M (same defaults)
    agents: {iso: [1, 3, 5, 7], iso-jam: [5, 7], dir: [1, 9], dir-jam: [3, 5, 7]}
  - name: set_mappo                        # one team-size-invariant MAPPO policy per scenario
    algo: set-mappo                        # (defaults.yaml set-mappo), trained in stages on
    agents: [9]                            # K = 1..9 (docs/scaling.md, F2), played at every K
    eval_agents: [1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 15, 20]   # 12, 15, 20: zero-shot
    set: ["hyperparams.stage_agents=[1,2,3,4,5,6,7,8,9]", "hyperparams.eval_agents=[12,15,20]",
          "eval.every=1000000"]
    play: best                             # its final model swings with the last stage's K (F2):
                                           # played by the best of its held-out evaluations (seed 31415)
  - name: maddpg
    algo: maddpg
    scenarios: [iso, iso-jam]
    agents: {iso: [1, 3, 5, 7, 9], iso-jam: [1, 3, 5]}   # the paper's MADDPG cells
    hyperparams: ../scratch/maddpg_iso.yaml
  - name: sac
    algo: sac
    scenarios: [iso]
    agents: [1, 3, 5]
  - name: ppo_slot
    algo: ppo
    view: slot
    scenarios: [iso]
    agents: [1, 3, 5]
scenarios: [iso, iso-jam, dir, dir-jam]
agents: [1, 3, 5, 7, 9]
seeds: [0, 1, 2]                          # seed 0 of every cell first, then 1 and 2 where the budget allows
steps:                                     # game steps per K
  mappo: {1: 1000000, 3: 4000000, 5: 6000000, 7: 6000000, 9: 6000000}
  mappo_9M: 9000000
  set_mappo: 11000000
  maddpg: {1: 480000, 3: 1440000, 5: 2400000, 7: 3360000, 9: 4320000}   # 480,000 x K
  sac: {1: 30000, 3: 400000, 5: 600000}        # SAC K = 3: 99 % at 200,000 but V rising (defaults.yaml sac.iso.3-5)
  ppo_slot: {1: 1500000, 3: 10000000, 5: 10000000}
eval:
  n_states: 1000
  seed: 20250101
