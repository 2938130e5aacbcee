"""The paper's published figures (docs/paper.md, "The published figures"): the reference code's
means over its own 10,000 states per K, K = 1, 3, 5, 7, 9, per learner and scenario, and its
baseline's (the paper's planner bookkeeping). They come from another implementation on other
states: the ratio to the paper's own baseline is the comparable figure, and only roughly.
The scaling figures, the sweep report and the docs' tables all read them from here.
"""

from __future__ import annotations

#: The table of the reference code's means, K = 1, 3, 5, 7, 9: scenario -> learner ->
#: {K: (V, success % or None)}; "-" entries are left out.
PAPER_RESULTS: dict[str, dict[str, dict[int, tuple[float, float | None]]]] = {
    "iso": {
        "MAPPO": {1: (0.849, 99.6), 3: (1.650, 99.2), 5: (3.214, 98.9), 7: (5.335, 99.6),
                  9: (7.009, 93.2)},
        "MADDPG": {1: (0.870, 100.0), 3: (1.462, 100.0), 5: (2.478, 100.0), 7: (2.931, 99.8),
                   9: (0.315, 94.8)},
    },
    "iso-jam": {
        "MAPPO": {7: (4.726, 100.0), 9: (4.847, 91.1)},
        "MADDPG": {1: (0.533, 84.3), 3: (0.397, 87.3), 5: (0.833, 96.9)},
    },
    "dir": {"MAPPO": {3: (1.238, 99.9), 5: (1.572, 99.8), 7: (1.968, 100.0)}},
    "dir-jam": {
        "MAPPO": {1: (0.575, 100.0), 3: (0.862, 99.1), 5: (0.793, 99.3), 7: (4.663, 99.0),
                  9: (2.073, 99.3)},
    },
}  # fmt: skip
#: The paper's baseline (planner bookkeeping) means of the reference code, K = 1, 3, 5, 7, 9.
PAPER_BASELINE: dict[str, dict[int, float]] = {
    "iso": {1: 0.878, 3: 1.702, 5: 3.246, 7: 5.605, 9: 8.644},
    "iso-jam": {1: 0.733, 3: 1.485, 5: 3.002, 7: 5.273, 9: 8.254},
    "dir": {1: 0.919, 3: 1.794, 5: 3.521, 7: 6.146, 9: 9.688},
    "dir-jam": {1: 0.766, 3: 1.566, 5: 3.167, 7: 5.595, 9: 8.847},
}


def paper_points(scenario: str) -> dict[str, dict[int, tuple[float, float | None]]]:
    """learner -> {K: (V / paper baseline V, success in [0, 1] or None)} for ``scenario``."""
    base = PAPER_BASELINE[scenario]
    out: dict[str, dict[int, tuple[float, float | None]]] = {}
    for learner, by_k in PAPER_RESULTS.get(scenario, {}).items():
        out[learner] = {
            K: (v / base[K], None if s is None else s / 100.0) for K, (v, s) in by_k.items()
        }
    return out


def paper_ratios(learner: str, scenario: str) -> list[tuple[int, float]]:
    """(K, the paper's V / its baseline's V) for ``learner`` in ``scenario``, K ascending."""
    return sorted((K, v) for K, (v, _) in paper_points(scenario).get(learner, {}).items())


#: A study cell's bar where the paper has no figure: success in % (SAC and PPO 95, others 98)
#: and this share of the baseline's V on the same states.
NO_FIGURE_SUCCESS = {"sac": 95.0, "ppo": 95.0}
NO_FIGURE_V_RATIO = 0.85


#: The paper's learner whose figures a from-scratch algorithm's cells are held to: set-mappo,
#: one team-size-invariant MAPPO policy for several K, is held to MAPPO's at each trained K.
PAPER_LEARNER = {"mappo": "MAPPO", "set-mappo": "MAPPO", "maddpg": "MADDPG"}
#: The bar of a team-size-invariant policy at a K it never trained on: success in % and this
#: share of the baseline's V on the same states.
ZERO_SHOT_SUCCESS = 95.0
ZERO_SHOT_V_RATIO = 0.8


def cell_target(algo: str, scenario: str, K: int, baseline_V: float) -> tuple[float, float, str]:
    """(the least success in %, the least V, what they are) for a from-scratch ``algo`` cell at
    a K it trained on: with the paper's figure for its learner (:data:`PAPER_LEARNER`), that V
    and that success (98 % where it is above 98 %); without one, 98 % (SAC and PPO 95 %) and
    0.85 x ``baseline_V``, the baseline's V on the same states."""
    learner = PAPER_LEARNER.get(algo)
    figure = PAPER_RESULTS.get(scenario, {}).get(learner or "", {}).get(K)
    if figure is not None:
        v, success = figure
        least = 98.0 if success is None or success > 98.0 else success
        return least, v, f"the paper's {learner}: V {v:.3f}, success {least:g} %"
    least = NO_FIGURE_SUCCESS.get(algo, 98.0)
    v = NO_FIGURE_V_RATIO * baseline_V
    return least, v, f"{least:g} %, V >= {NO_FIGURE_V_RATIO} x the baseline's ({v:.3f})"


def zero_shot_target(baseline_V: float) -> tuple[float, float, str]:
    """(the least success in %, the least V, what they are) of a team-size-invariant policy at
    a K it never trained on: :data:`ZERO_SHOT_SUCCESS` and :data:`ZERO_SHOT_V_RATIO` x
    ``baseline_V``, the baseline's V on the same states."""
    v = ZERO_SHOT_V_RATIO * baseline_V
    return ZERO_SHOT_SUCCESS, v, (f"zero-shot: {ZERO_SHOT_SUCCESS:g} %, V >= "
                                  f"{ZERO_SHOT_V_RATIO} x the baseline's ({v:.3f})")  # fmt: skip
