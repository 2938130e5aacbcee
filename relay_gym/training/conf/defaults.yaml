# relay-train's defaults table: per algorithm, then scenario, then K (format: the docstring of
# relay_gym/training/frameworks.py). Merged over the settings' own defaults and under
# --hyperparams and --set; config.yaml's sources say which entries a run used.
#
#   ALGO:
#     base: {settings}              every scenario and K
#     scenarios:
#       SCENARIO | "*":             iso, iso-jam, dir, dir-jam, or any
#         K | "A-B" | "A+" | "*": {settings}
#     warm_start:                   with --warm-start EXPERT only, merged after the entries above
#       base: {settings}            the fine-tune settings after an imitation of the expert
#       scenarios: {...}            as above
#
# The defaults are the learner alone: no entry outside a warm_start section imitates an expert.
# The base entries are the per-algorithm defaults of the first training round; tuned
# (algorithm, scenario, K) entries go under "scenarios", each with a comment saying what it
# reached on held-out states and with which command.

ppo:
  base:
    action_type: discrete
    hyperparams:
      n_steps: 64
      n_epochs: 4
      batch_size: 1024
      policy_kwargs: {net_arch: [64, 64]}
  scenarios:
    iso:
      # from scratch (train/scratch/ppo_game_iso_K1.yaml): on the game view (relay-train --algo
      # ppo --view game --scenario iso --agents 1 --steps 1500000) 100 % and V 0.950 and 0.956 x
      # the baseline's on 200 held-out states with seeds 1 and 2 (about 2 min each; at 500,000
      # game steps seed 0 100 %, seed 1 81.5 %); on the slot view, seed 0, 1,500,000 game
      # steps: 100 %, 0.957 x in 98 s. MAPPO's base choices (entropy 0.01, 128 x 128)
      1:
        hyperparams:
          learning_rate: 0.0003
          ent_coef: 0.01
          policy_kwargs: {net_arch: [128, 128]}
        eval: {every: 50000}
        checkpoint_every: 50000
      # from scratch with the paper's aids (train/ppo_slot_iso_K3_big.yaml, models/
      # ppo_slot_iso_K3_aids.zip): with --steps 10000000, 97.5 % and V 0.931 x the baseline's on
      # 200 held-out states (15.2 min); with --steps 5000000, 100 % but V 0.895 x (the aids and
      # the learning rate are shares of --steps). K = 5 uses it unchanged, chosen before its
      # first run (the study's cell, train/grids/scratch_study.yaml, --steps 10000000: 0.86 x
      # at 2.2M, 0.93 x at 4M on 200 held-out states; the final model on 1,000 of seed 777
      # 99.8 %, V 0.950 x the baseline's, models/ppo_slot_iso_K5.zip)
      "3-5":
        critic: local
        observation: local
        n_games: 64
        hyperparams:
          n_steps: 64
          batch_size: 2048
          n_epochs: 5
          learning_rate: lin_3e-4
          gae_lambda: 0.95
          clip_range: 0.2
          ent_coef: 0.0
          policy_kwargs: {net_arch: [128, 128]}
        aids:
          bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: 0.3333333333333333}
          curriculum: {share: 0.5, start: 0.5, end: 2.0}
        eval: {every: 100000}
        checkpoint_every: 100000
      # K = 3: the same, with the aids counted in episodes of each game (the windows that 1/3
      # and 1/2 of 10M game steps gave, from the run's episode lengths) and a constant learning
      # rate, so nothing depends on --steps. relay-train --algo ppo --view slot --scenario iso
      # --agents 3 --steps 10000000 --seed 0 --set aids.bonus.share=null aids.bonus.episodes=3140
      # aids.curriculum.share=null aids.curriculum.episodes=4690 hyperparams.learning_rate=0.0003
      # (stopped at 6.96M and resumed; 30 min on 2 cores shared with a second run): 200 held-out
      # states 0.888 x the baseline's at 3M, 0.896 x at 6.5M, 100 % and 0.90 x from 9M on; the
      # final model on 1,000 of seed 777 99.2 %, V 0.893 x (models/ppo_slot_iso_K3.zip). The
      # "3-5" entry alone, the study's cell: 0.885 x at 10M (200 states), 0.880 x (seed 777)
      3:
        hyperparams: {learning_rate: 0.0003}
        aids:
          bonus: {share: null, episodes: 3140}
          curriculum: {share: null, episodes: 4690}
  warm_start:
    # --warm-start: imitating the expert's training episodes, then a cautious fine-tune
    # (train/ppo_bc_slot.yaml's settings: the shipped ppo_pl_* models with --warm-start
    # planner); slot view only
    base: &sb3_warm_start
      action_type: continuous
      aids: null            # the from-scratch entries' aids are not the fine-tune's
      critic: local
      observation: local
      n_games: 64
      hyperparams:
        n_steps: 64
        batch_size: 2048
        n_epochs: 4
        learning_rate: 0.00005
        gae_lambda: 0.95
        clip_range: 0.1
        ent_coef: 0.0
        policy_kwargs: {net_arch: [128, 128]}
      warm_start: {n_states: 4000, epochs: 10, batch_size: 4096, learning_rate: 0.001,
                   log_std: -1.0}
      eval: {every: 50000}
      checkpoint_every: 50000

a2c:
  base:
    action_type: discrete
    hyperparams: {n_steps: 8}
  warm_start:
    # --warm-start: ppo's warm start, fine-tuned by A2C with a smaller learning rate (5e-5 lost
    # V over 300k game steps after a planner warm start, 1e-5 kept it; docs/probes.md, A1-A2)
    base:
      <<: *sb3_warm_start
      hyperparams:
        n_steps: 16
        learning_rate: 0.00001
        gae_lambda: 0.95
        ent_coef: 0.0
        policy_kwargs: {net_arch: [128, 128]}

sac:
  base: &off_policy
    action_type: continuous
    n_games: 16
    hyperparams: {learning_starts: 1000, batch_size: 256, train_freq: 1, gradient_steps: 1,
                  buffer_size: 300000}
  scenarios:
    iso:
      # tuned: a fixed entropy coefficient (auto stands still), 8 gradient steps per vector
      # step, 64 x 64 networks; train/defaults/sac_iso_K1.yaml; docs/probes.md, S3 and S4
      1:
        hyperparams: {gradient_steps: 8, ent_coef: 0.005, policy_kwargs: {net_arch: [64, 64]}}
        eval: {every: 10000}
        checkpoint_every: 10000
      # the K = 1 entry at K = 3 (relay-train --algo sac --scenario iso --agents 3 --steps 200000
      # --seed 0 --hyperparams train/defaults/sac_iso_K1.yaml): 0 % until 150,000 game steps,
      # then 98 % at 175,000 and 99 %, V 0.673 x the baseline's at 200,000 on 200 held-out
      # states (the base entry: 0 % at 200,000). K = 5 takes it unchanged, chosen before its
      # first run. The study's runs (relay-train --algo sac --scenario iso --agents 3 --steps
      # 400000 --seed 0; --agents 5 --steps 600000), on 1,000 held-out states (seed 777): K = 3
      # 99.9 %, V 0.987 x the baseline's; K = 5 100 %, V 0.784 x (models/sac_iso_K3.zip, K5.zip)
      "3-5":
        hyperparams: {gradient_steps: 8, ent_coef: 0.005, policy_kwargs: {net_arch: [64, 64]}}
        eval: {every: 25000}
        checkpoint_every: 25000

td3:
  base: *off_policy
  scenarios:
    iso:
      # tuned: SAC's K = 1 entry with Gaussian exploration noise of std 0.2 (0.1: 95 % at
      # 30k game steps; 0.2: 100 % at 40k); docs/probes.md, T1-T2
      1:
        hyperparams: {gradient_steps: 8, noise_type: normal, noise_std: 0.2,
                      policy_kwargs: {net_arch: [64, 64]}}
        eval: {every: 10000}
        checkpoint_every: 10000

mappo:
  # BenchMARL MAPPO: shared actor on the local view, centralized critic on the global state
  base: &on_policy_marl
    action_type: discrete
    observation: local
    n_games: 120
    hyperparams:
      frames_per_batch: 6000
      experiment: {lr: 0.0003, gamma: 0.99, on_policy_n_minibatch_iters: 4,
                   on_policy_minibatch_size: 1000}
      algorithm: {entropy_coef: 0.01}
      model: {num_cells: [128, 128]}
  scenarios:
    "*":
      # tuned: the paper's aids counted in episodes of each game, not in shares of --steps, so
      # the schedule does not depend on the planned length: the exchange bonus in each game's
      # first 150 episodes, the curriculum band widening from rho / 2 to 2 rho over its first
      # 250 (120 games: 18,000 and 30,000 episodes). Probes, seed 0, --steps 2500000, 200
      # held-out states: iso K = 5 0 % until 0.5M, 97 % at 1.0M, 99 % and V 0.81 x the
      # baseline's at 2.5M; dir K = 5 0 % until 1.0M, 97.5 % at 1.25M, 85 to 93 % and V 0.6 to
      # 0.7 x up to 2.25M. The same onset as the share-based windows (dir K = 5 at 6M game
      # steps: 96 % at 1.35M, 98.7 % and V 2.992 at the end, models/mappo_dir_K5.pt): V keeps
      # rising long after the aids end, so K >= 5 wants 6M game steps (train/grids/scratch_study.yaml).
      # iso K = 3 (relay-train --algo mappo --scenario iso --agents 3 --steps 6000000 --seed 0,
      # 845 s and, run again, 870 s on 2 cores shared with a second run; the same curve and the
      # same final model both times): 99.4 % and V 1.631 on 1,000 held-out states (seed 777; the
      # baseline 1.712); at 4M, 99.5 % and 1.608. With --steps 9000000 (the study's mappo_9M
      # cells, seed 0; at iso K = 3 and 5 their curves repeat the shorter runs' up to their end):
      # on 1,000 of seed 777 iso K = 1 100 %, V 0.856; K = 3 99.7 %, 1.641; K = 5 99.9 %,
      # 3.120; K = 7 98.5 %, 5.053; iso-jam K = 5 98.6 %, 0.903 x the baseline's; K = 7
      # 97.2 %, 0.829 x; dir K = 1 99.8 %, 0.984 x; dir-jam K = 3 98.8 %, V 1.333
      # (models/mappo_*.pt)
      "1-9":
        aids: &aids_in_episodes
          bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: null, episodes: 150}
          curriculum: {share: null, episodes: 250, start: 0.5, end: 2.0}
        eval: {every: 250000}
    dir-jam:
      # the windows of the reference code (417 episodes per game, 50,040 in all; train/
      # aids_episodes.yaml): relay-train --algo mappo --scenario dir-jam --agents 7 --steps
      # 6000000 --seed 0 --set aids.bonus.episodes=417 aids.curriculum.episodes=417, stopped at
      # 3.1M: 0 % until 2.5M game steps, then 83.5 % at 2.75M and 97 %, V 0.51 x the baseline's
      # at 3.0M on 200 held-out states; with the "*" windows (150, 250) K = 7 and 9 stood still
      # (0 % at every evaluation through 6M). The study's run of K = 7 (the same command without
      # --set: the same curve), on 1,000 held-out states (seed 777): 99.2 %, V 0.758 x the
      # baseline's (models/mappo_dir-jam_K7.pt). K = 9 takes it unchanged, chosen before its
      # first run (the study's cell, --steps 6000000: 0 % until 2.25M, 95.5 % at 3.0M on 200
      # held-out states; the final model on 1,000 of seed 777 99.1 %, V 0.752 x the
      # baseline's, models/mappo_dir-jam_K9.pt)
      "7-9": &long_aid_windows
        aids:
          bonus: {episodes: 417}
          curriculum: {episodes: 417}
    dir:
      # dir-jam's K = 7 entry, chosen before the first run with it (with the "*" windows: 0 %
      # through 2.9M game steps). relay-train --algo mappo --scenario dir --agents 9 --steps
      # 6000000 --seed 0: 99 % at 2.5M on 200 held-out states; the final model on 1,000 of seed
      # 777 98.3 %, V 0.849 x the baseline's; with --steps 9000000 (the study's mappo_9M cell)
      # 98.6 %, V 0.897 x (models/mappo_dir_K9.pt)
      9: *long_aid_windows
  warm_start:
    # --warm-start: a continuous actor that imitated the expert, then a cautious PPO fine-tune,
    # no aids (with the planner: docs/probes.md, W1 to W5: iso K = 3 at 100 % and V 1.72 on
    # held-out states within 600,000 frames; K = 9 and dir K = 5 deliver; the shipped
    # mappo_pl_*.pt models)
    base: &marl_warm_start
      action_type: continuous
      aids: null
      warm_start: {n_states: 4000, epochs: 10, batch_size: 512, learning_rate: 0.001,
                   log_std: -1.0}
      hyperparams:
        experiment: {lr: 0.00003}
        algorithm: {entropy_coef: 0.0, clip_epsilon: 0.1}
      eval: {every: 120000}
    scenarios:
      iso:
        # one pass over each batch instead of four, 2.2 times the frames/s at K = 9 with the
        # same held-out V after 600,000 frames and a higher one after the same minutes
        # (docs/probes.md, W2, W9, W12); in dir at K = 5 one pass cost 1.8 % of V (W3, W10)
        9:
          hyperparams:
            experiment: {on_policy_n_minibatch_iters: 1}

ippo:
  # BenchMARL IPPO: shared actor and critic, both on the local view
  base: *on_policy_marl
  scenarios:
    iso:
      # tuned: the paper's aids (train/aids_paper.yaml); docs/probes.md, I1 (relay-train --algo
      # ippo --agents 3 --steps 1500000 --hyperparams train/aids_paper.yaml: 99.7 %, V 1.527 =
      # 0.888 x the baseline's on 300 held-out states)
      3:
        aids:
          bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: 0.3333333333333333}
          curriculum: {share: 0.5, start: 0.5, end: 2.0}
        eval: {every: 120000}
  warm_start:
    # --warm-start: MAPPO's (with the planner: docs/probes.md, IW1 to IW4: iso K = 9 at 100 %
    # and V 0.99 x the baseline's on held-out states after 600,000 frames; iso K = 3, dir and
    # dir-jam K = 5 above the baseline)
    base: *marl_warm_start

maddpg:
  # BenchMARL MADDPG on the paper's MADDPG view, centralized critic on the state and all actions
  base:
    action_type: continuous
    observation: maddpg
    n_games: 60
    hyperparams: &off_policy_marl
      frames_per_batch: 6000
      experiment: {lr: 0.0003, gamma: 0.99, off_policy_n_optimizer_steps: 100,
                   off_policy_train_batch_size: 512, off_policy_memory_size: 300000}
      model: {num_cells: [128, 128]}
  scenarios:
    iso:
      # tuned: 250 updates of batch 512 per batch and the curriculum without the exchange bonus
      # (with it, success collapses after the bonus ends); docs/probes.md, D4, D8, D9
      1:
        hyperparams: {experiment: {off_policy_n_optimizer_steps: 250}}
        aids:
          bonus: null
          curriculum: {share: 0.5, start: 0.5, end: 2.0}
        eval: {every: 48000}
      # tuned: K = 1's settings; 100 % and V 1.505 on held-out states after 1.44M frames
      # (docs/probes.md, D10, D11)
      3:
        hyperparams: {experiment: {off_policy_n_optimizer_steps: 250}}
        aids:
          bonus: null
          curriculum: {share: 0.5, start: 0.5, end: 2.0}
        eval: {every: 96000}

masac:
  # BenchMARL MASAC on the local view, centralized critics on the global state
  base:
    action_type: continuous
    observation: local
    n_games: 60
    hyperparams: *off_policy_marl
  scenarios:
    iso:
      # tuned: a fixed entropy coefficient (the learned one from 1.0 stands still) and the
      # curriculum without the exchange bonus (the bonus era's peak falls after it ends);
      # docs/probes.md, Q1-Q7
      1:
        hyperparams: {algorithm: {fixed_alpha: true, alpha_init: 0.005}}
        aids:
          bonus: null
          curriculum: {share: 0.5, start: 0.5, end: 2.0}
        eval: {every: 50000}

set-mappo:
  base:
    # the K of the stages: --agents 1-9 (a list or a range; hyperparams.stage_agents). From
    # scratch with MAPPO's aids in episodes (its "*" entry; not probed without them): relay-train
    # --algo set-mappo --scenario iso --agents 1 3 5 --steps 9000000 --seed 0 --set
    # 'hyperparams.eval_agents=[7,9]' eval.every=500000 (39 min beside a second run; docs/
    # scaling.md, F1): its best model (6.0M game steps, 2M per K) on 1,000 held-out states (seed
    # 777) 100 %, V 0.853 at K = 1; 99.4 %, 1.627 at K = 3; 99.6 %, 3.118 at K = 5; never
    # trained on, 97.5 %, 5.036 at K = 7 and 91.7 %, 6.925 at K = 9 (per-K MAPPO after 9M game
    # steps each: 0.856, 1.641, 3.120, 5.053). The held-out V swings between stages (the stage's
    # K pulls the policy): with --agents 1-9 --steps 11000000 (F2, stopped at 8M) the K >= 6 fell
    # to 34 to 78 % success at 2M after the small-K stages and K = 9 to 81.5 % at 8M, while its
    # best model (6.0M) on 1,000 of seed 777 gave 99.6 to 100 % and V 0.881 to 0.958 x the
    # baseline's at every K = 1 to 9 (V 5.353 at K = 7, 8.269 at K = 9) and, never trained on,
    # 99.1 %, 0.913 x at K = 12; 91.0 %, 0.774 x at K = 15; 42.9 % at K = 20
    action_type: discrete
    hyperparams: {stage_steps: 50000}
    aids: *aids_in_episodes
  scenarios:
    iso-jam:
      # a curriculum over team size: K = 1 alone for 4 stages, then one more K every 4 stages
      # (all nine from stage 32, 1.6M game steps). Without it (the base, the study's cell,
      # seed 0) every K stood still: 0 to 1 % on 200 held-out states at 1M and 2M game steps
      # (K = 1 alone learns in 150,000 game steps: the K >= 2 stages that never deliver pull the
      # shared policy to standing still). With it (relay-train --algo set-mappo --scenario
      # iso-jam --agents 1-9 --steps 3000000 --seed 0 --set hyperparams.stage_grow=4
      # eval.every=250000 eval.n_states=100, stopped at 1.75M; docs/scaling.md, G4): at 1.0M
      # 93 to 100 % and V 0.72 to 0.97 x the baseline's at every K = 1 to 9 on 100 held-out
      # states; at 1.5M 95 to 99 % at K >= 2, K = 1 at 73 %; at 1.75M K = 1 and 2 at 67 and
      # 83 %, K >= 3 at 94 to 100 % (the large K's stages pull the small K's play: the swings of
      # F2 stay, the best model is played)
      "1-9":
        hyperparams: {stage_grow: 4}
    dir:
      # the same curriculum over team size. Probes on 100 held-out states, seed 0 (relay-train
      # --algo set-mappo --scenario dir --agents 1-9 --steps 3000000 --seed 0 --set
      # hyperparams.stage_grow=4 eval.every=250000 eval.n_states=100, stopped at 1.25M; and the
      # same without stage_grow, stopped at 0.75M; docs/scaling.md, G4 and G0): at 0.75M game
      # steps 100 % at every K and V 0.57 to 0.96 x the baseline's with it, 40 to 90 % and V
      # 0.05 to 0.73 x without it. The study's cell (train/grids/scratch_study.yaml, 11M game
      # steps, its best model the last, models/mappo_set_dir.set.pt) on 1,000 states of seed
      # 777: 97.7 to 100 % and V 0.962 to 1.067 x at K = 1 to 9; never trained on, K = 12, 15, 20
      # at 98.6 to 100 % and 1.089 to 1.120 x
      "1-9":
        hyperparams: {stage_grow: 4}
    dir-jam:
      # the same curriculum over team size. Without it (the study's cell, seed 0) every K stood
      # still: 0 to 1.5 % on 200 held-out states through 2.1M game steps (docs/scaling.md, G0).
      # With it (relay-train --algo set-mappo --scenario dir-jam --agents 1-9 --steps 3000000
      # --seed 0 --set hyperparams.stage_grow=4 eval.every=250000 eval.n_states=100, stopped at
      # 1.25M; docs/scaling.md, G4): at 1.0M 90 to 100 % at every K = 2 to 9 and V 0.58 to
      # 0.73 x the baseline's on 100 held-out states, K = 1 at 57 % after 97 % at 0.5M. The
      # study's cell (11M game steps, its best model at 9.0M, models/mappo_set_dir-jam.set.pt) on
      # 1,000 states of seed 777: 98.4 to 100 % and V 0.895 to 0.979 x at K = 1 to 9; K = 12,
      # 15, 20 at 98.6, 95.8, 90.3 % and 0.841, 0.777, 0.644 x
      "1-9":
        hyperparams: {stage_grow: 4}
  warm_start:
    # --warm-start: a continuous actor that imitated the expert at every stage K, then a
    # cautious PPO fine-tune (with the planner: the recipe of the shipped set models;
    # docs/scaling.md, S1 to S4)
    base:
      action_type: continuous
      aids: null
      warm_start: {n_states: 1500, epochs: 4, batch_size: 512}
      hyperparams: {lr: 0.00003, clip: 0.1, ent_coef: 0.0}
      eval: {every: 225000, n_states: 100}
    scenarios:
      iso-jam:
        "1-9":  # the imitation gives every K at once: no curriculum over team size
          hyperparams: {stage_grow: 0}
      dir:
        "1-9":
          hyperparams: {stage_grow: 0}
      dir-jam:
        "1-9":
          hyperparams: {stage_grow: 0}
