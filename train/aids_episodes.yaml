comment: >-
  The paper's training aids (docs/game.md, "Training aids") with the reference code's values, counted
  in episodes of each game instead of shares of --steps, so a run's schedule does not depend on
  its planned length (nor moves when a run is resumed with a longer --steps): the exchange bonus
  (+0.25 receiver, +0.25 passer, +1.0 deliverer) in the first 417 episodes of each game, and the
  curriculum band |y| <= h / 2 widening from rho / 2 to 2 rho over the first 417 episodes of each
  game. The reference code ran 10 environments for 5,000 episodes each (50,000 aided episodes);
  BenchMARL MAPPO's 120 games (n_games, set here because the window is per game) at 417 episodes
  each are the same 50,040 episodes. In the share-based recipe at 6M game steps (issue 32's dir
  K = 5 run) the bonus covered the first 2M game steps, about 417 episodes of 40 steps per game.
  Everything else is the algorithm's shipped default (use with --defaults base). Measured
  (MAPPO, dir, K = 5, seed 0, 6M game steps, 25 min on the loaded 2-core machine): held-out
  success 0 % until 0.9M, 96 % at 1.35M; the final model 98.0 % and V 0.909 x the baseline's on
  200 held-out states (seed 27182):
  relay-train --algo mappo --scenario dir --agents 5 --steps 6000000 --seed 0 --defaults base
  --hyperparams train/aids_episodes.yaml --set eval.every=150000 --out RUN
n_games: 120
aids:
  bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: null, episodes: 417}
  curriculum: {share: null, episodes: 417, start: 0.5, end: 2.0}
