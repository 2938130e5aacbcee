"""Scaling figures: V / baseline V and success against K (``relay-eval plot scaling``).

From one or more relay-eval ``results.csv`` files (per-state rows), for one scenario:

* per policy and K, ``V_ratio`` = mean V of the policy / mean V of the baseline **on the same
  states** (the states both were played on, paired by ``idx``), and ``success`` = the policy's
  share of delivered episodes on those states;
* the baseline is the reference line V_ratio = 1; the planner, when its rows are there, is drawn
  like the policies;
* the paper's MAPPO and MADDPG (SPEC.md, "The published figures", the reference code's per-state
  means over its own 10,000 states) as points: their V over the paper's baseline V (its planner
  bookkeeping) at the same K, and MAPPO's success. They are another implementation on other
  states, so they are orientation, not a paired comparison.

A K at which a policy was trained can be marked (``trained``: label -> K list), so zero-shot K
stand out.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from relay_gym.evaluation.paper_results import paper_points


def read_many(paths: Sequence[str | os.PathLike]) -> dict[str, np.ndarray]:
    """The rows of several results.csv files as one set of columns (``ValueError`` for a
    missing file)."""
    from relay_gym.evaluation.results import read_results

    parts = []
    for path in paths:
        if not Path(path).is_file():
            raise ValueError(f"--results: {str(path)!r} does not exist")
        parts.append(read_results(path))
    return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}


def scaling_rows(
    results: Mapping[str, np.ndarray],
    policies: Sequence[str],
    scenario: str,
    baseline: str = "baseline",
) -> list[dict]:
    """One row per (policy, K) found with the baseline: ``policy``, ``K``, ``n`` (paired
    states), ``V_mean``, ``baseline_V_mean``, ``V_ratio``, ``success``. ``results`` holds the
    columns of :func:`relay_gym.evaluation.results.read_results`."""
    rows = []
    in_scenario = results["scenario"] == scenario
    for policy in policies:
        for K in sorted(set(results["K"][in_scenario & (results["policy"] == policy)].tolist())):
            sel = in_scenario & (results["K"] == K)
            pol = sel & (results["policy"] == policy)
            base = sel & (results["policy"] == baseline)
            common, ip, ib = np.intersect1d(
                results["idx"][pol], results["idx"][base], return_indices=True
            )
            if common.size == 0:
                continue
            v = results["V"][pol][ip]
            vb = results["V"][base][ib]
            rows.append({
                "policy": policy, "K": int(K), "n": int(common.size),
                "V_mean": float(v.mean()), "baseline_V_mean": float(vb.mean()),
                "V_ratio": float(v.mean() / vb.mean()) if vb.mean() != 0 else float("nan"),
                "success": float(results["success"][pol][ip].mean()),
            })  # fmt: skip
    return rows


def plot_scaling(
    results: Mapping[str, np.ndarray],
    out_stem: str | os.PathLike,
    policies: Sequence[str],
    scenario: str = "iso",
    labels: Sequence[str] | None = None,
    trained: Mapping[str, Sequence[int]] | None = None,
    baseline: str = "baseline",
) -> list[Path]:
    """Two panels against K, V / baseline V and success, for ``policies`` (their labels in the
    results; "planner" among them is drawn as the planner reference), with the baseline line
    and the paper's points (module docstring); writes STEM.png and STEM.pdf."""
    from relay_gym.evaluation.figures import _new_figure, _save

    labels = list(labels) if labels else list(policies)
    if len(labels) != len(policies):
        raise ValueError(f"--labels: got {len(labels)} labels for {len(policies)} policies")
    from relay_gym.evaluation.results import check_labels

    check_labels(results, [*policies, baseline], "plot scaling")
    rows = scaling_rows(results, policies, scenario, baseline)
    if not rows:
        raise ValueError(
            f"plot scaling: no rows of {list(policies)} paired with {baseline!r} in "
            f"scenario {scenario!r}"
        )
    fig = _new_figure(10.0, 4.0)
    ax_v, ax_s = fig.subplots(1, 2)
    for policy, label in zip(policies, labels, strict=True):
        mine = [r for r in rows if r["policy"] == policy]
        if not mine:
            continue
        ks = [r["K"] for r in mine]
        style = {"linestyle": "--", "color": "tab:gray"} if policy == "planner" else {}
        ax_v.plot(ks, [r["V_ratio"] for r in mine], marker="o", label=label, **style)
        ax_s.plot(ks, [100 * r["success"] for r in mine], marker="o", label=label, **style)
        seen = set((trained or {}).get(policy, []))
        hit = [r for r in mine if r["K"] in seen]
        if hit:
            ax_v.scatter([r["K"] for r in hit], [r["V_ratio"] for r in hit], s=120,
                         facecolors="none", edgecolors="k", zorder=3)  # fmt: skip
    ax_v.axhline(1.0, color="k", linewidth=1, label="baseline")
    ax_s.axhline(100.0, color="k", linewidth=1, label="baseline")
    for learner, marker in (("MAPPO", "s"), ("MADDPG", "^")):
        pts = paper_points(scenario).get(learner)
        if not pts:
            continue
        ks = sorted(pts)
        ax_v.scatter(ks, [pts[k][0] for k in ks], marker=marker, color="tab:red",
                     label=f"paper {learner} / paper baseline")  # fmt: skip
        with_s = [k for k in ks if pts[k][1] is not None]
        ax_s.scatter(with_s, [100 * pts[k][1] for k in with_s], marker=marker,
                     color="tab:red", label=f"paper {learner}")  # fmt: skip
    ax_v.set_xlabel("K (drones)")
    ax_v.set_ylabel("mean V / mean baseline V (same states)")
    ax_s.set_xlabel("K (drones)")
    ax_s.set_ylabel("success [%]")
    title = f"{scenario}: circled K were trained on" if trained else scenario
    ax_v.set_title(title)
    ax_v.legend(fontsize=7)
    ax_s.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out_stem)
