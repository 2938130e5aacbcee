comment: >-
  The paper's training aids (docs/game.md, "Training aids") with the reference code's values: the
  exchange bonus (+0.25 receiver, +0.25 passer, +1.0 deliverer) for the first third of training,
  and the curriculum band |y| <= h / 2 widening from rho / 2 to 2 rho over the first half.
  Everything else is the algorithm's shipped default.
aids:
  bonus: {receive: 0.25, passed: 0.25, deliver: 1.0, share: 0.3333333333333333}
  curriculum: {share: 0.5, start: 0.5, end: 2.0}
