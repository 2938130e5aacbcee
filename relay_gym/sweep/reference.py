"""The paper's published means (SPEC.md, "The published figures"), as reference points.

SPEC.md's table of the reference code's per-scenario results: V mean over its own 10,000 states
per K, for MAPPO, MADDPG and the baseline as the paper's planner book-keeps it. The report draws
``V / baseline V`` of MAPPO and MADDPG from it next to a sweep's intervals: the ratio within the
paper's own numbers, since its states and its baseline's bookkeeping are not this project's
(SPEC.md), so only the ratios are comparable, and only roughly.
"""

from __future__ import annotations

#: K of the table's columns.
REFERENCE_K = (1, 3, 5, 7, 9)
_NA = None
#: (learner, scenario) -> V mean per K of :data:`REFERENCE_K` (None: no result file).
REFERENCE_V: dict[tuple[str, str], tuple[float | None, ...]] = {
    ("MAPPO", "iso"): (0.849, 1.650, 3.214, 5.335, 7.009),
    ("MAPPO", "iso-jam"): (_NA, _NA, _NA, 4.726, 4.847),
    ("MAPPO", "dir"): (_NA, 1.238, 1.572, 1.968, _NA),
    ("MAPPO", "dir-jam"): (0.575, 0.862, 0.793, 4.663, 2.073),
    ("MADDPG", "iso"): (0.870, 1.462, 2.478, 2.931, 0.315),
    ("MADDPG", "iso-jam"): (0.533, 0.397, 0.833, _NA, _NA),
    ("baseline", "iso"): (0.878, 1.702, 3.246, 5.605, 8.644),
    ("baseline", "iso-jam"): (0.733, 1.485, 3.002, 5.273, 8.254),
    ("baseline", "dir"): (0.919, 1.794, 3.521, 6.146, 9.688),
    ("baseline", "dir-jam"): (0.766, 1.566, 3.167, 5.595, 8.847),
}
REFERENCE_LEARNERS = ("MAPPO", "MADDPG")


def reference_ratios(learner: str, scenario: str) -> list[tuple[int, float]]:
    """(K, learner's V / baseline V) of the paper's table for ``scenario`` (where both exist)."""
    values = REFERENCE_V.get((learner, scenario))
    base = REFERENCE_V.get(("baseline", scenario))
    if values is None or base is None:
        return []
    return [(K, v / b) for K, v, b in zip(REFERENCE_K, values, base, strict=True)
            if v is not None and b is not None]  # fmt: skip
