"""relay-sweep report on a hand-made results tree: a set-mappo cell evaluated at several K
(``eval_agents``) gives a row per evaluated K, marked with the K it was trained on and whether
the K is zero-shot; a per-K learner's cell its one row. Every figure is worked out by hand from
the per-state values written below. The report is of the grid (``sweep.json``'s plan): every
cell that is not finished is listed with its state and the report says it is partial."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from relay_gym.evaluation.results import RESULT_COLUMNS
from relay_gym.sweep import report

# per evaluated K: the states' R, the baseline's V, and per seed {idx: (V, success)}
SET_CELL = {
    1: ([1.2, 2.5], [1.0, 0.5], [{0: (1.0, 1), 1: (1.0, 1)}, {0: (0.5, 1), 1: (1.5, 1)}]),
    2: ([2.2, 3.5], [2.5, 1.0], [{0: (2.0, 0), 1: (9.0, 1)}, {0: (3.0, 1), 1: (5.0, 1)}]),
    3: ([3.2, 4.5], [2.0, 2.0], [{0: (1.0, 1), 1: (3.0, 1)}, {0: (2.0, 1), 1: (0.0, 0)}]),
}
PPO_CELL = {1: ([1.2, 2.5], [1.0, 0.5], [{0: (0.5, 1), 1: (0.7, 1)}])}


def _line(idx: int, K: int, policy: str, R: float, V: float, success: int) -> str:
    row = {"idx": idx, "K": K, "scenario": "iso", "policy": policy, "R": repr(R),
           "success": success, "T_del": 10, "D_tot": repr(1.5), "V": repr(V),
           "budget": repr(4.0)}  # fmt: skip
    return ",".join(str(row[c]) for c in RESULT_COLUMNS)


def _cell(out, name: str, cell_K: int, data: dict, frames_per_k: dict | None,  # noqa: ANN001
          warm_start: str | None = None) -> None:  # fmt: skip
    """The files of a finished cell: relay-train's (status, final model, config.yaml with the
    warm start), relay-eval's (run.json naming the final model, results, summary)."""
    n_seeds = len(next(iter(data.values()))[2])
    for seed in range(n_seeds):
        run = out / name / "iso" / str(cell_K) / str(seed)
        (run / "eval").mkdir(parents=True)
        status = {"state": "finished", "game_steps": 32, "elapsed_s": 90.0}
        if frames_per_k is not None:
            status["frames_per_k"] = frames_per_k
        (run / "status.json").write_text(json.dumps(status))
        ws = None if warm_start is None else {"expert": warm_start, "n_states": 10}
        (run / "config.yaml").write_text(json.dumps({"settings": {"warm_start": ws}}))
        model = run / "final_model.zip"
        model.write_bytes(f"model {name} {seed}".encode())
        label = f"{name}/iso/{cell_K}/{seed}"
        spec = {"path": str(model), "sha256": hashlib.sha256(model.read_bytes()).hexdigest()}
        (run / "eval" / "run.json").write_text(json.dumps({"policies": {label: spec}}))
        lines = [",".join(RESULT_COLUMNS)]
        summary = ["scenario,K,policy,n"]
        for K, (R, base, per_seed) in data.items():
            for i, (r, v) in enumerate(zip(R, base, strict=True)):
                lines.append(_line(i, K, "baseline", r, v, 1))
            for i, (v, ok) in per_seed[seed].items():
                lines.append(_line(i, K, label, R[i], v, ok))
            summary += [f"iso,{K},baseline,{len(R)}", f"iso,{K},{label},{len(per_seed[seed])}"]
        (run / "eval" / "results.csv").write_text("\n".join(lines) + "\n")
        (run / "eval" / "summary.csv").write_text("\n".join(summary) + "\n")


#: The grid of the tree: ppo and set_12, K = 1 and 2, seeds 0 and 1, 2 states at each K.
PLAN = {
    "algorithms": [{"name": "ppo", "algo": "ppo", "steps": 32, "eval_agents": []},
                   {"name": "set_12", "algo": "set-mappo", "steps": 32,
                    "eval_agents": [1, 2, 3]}],
    "scenarios": ["iso"], "agents": [1, 2], "seeds": [0, 1],
    "eval": {"n_states": 2, "seed": 0},
}  # fmt: skip
#: The cells of PLAN that are not finished in ``tree``: (algorithm, K, seed, state).
NOT_FINISHED = [("ppo", 1, 1, "missing"), ("ppo", 2, 0, "missing"), ("ppo", 2, 1, "missing"),
                ("set_12", 1, 0, "missing"), ("set_12", 1, 1, "missing")]  # fmt: skip


@pytest.fixture
def tree(tmp_path):
    out = tmp_path / "out"
    _cell(out, "set_12", 2, SET_CELL, {"1": 16, "2": 16}, "planner")  # trained on K = 1, 2
    _cell(out, "ppo", 1, PPO_CELL, None)  # a per-K learner: trained on its cell's K
    (out / "ppo" / "iso" / "1" / "1").mkdir()  # a seed never started
    (out / "sweep.json").write_text(json.dumps({"plan": PLAN}))
    return out


# (algorithm, cell K, K, trained K, zero-shot, seeds, common states, success, V mean, V IQM,
#  baseline V, V / baseline V, P(V > baseline V)), from the values above:
EXPECTED = [
    # ppo K = 1: V 0.5, 0.7 against 1.0, 0.5: one win in two states
    ("ppo", 1, 1, "1", "no", 1, 2, 1.0, 0.6, 0.6, 0.75, 0.8, 0.5),
    # K = 1: V (1 + 1 + 0.5 + 1.5) / 4 = 1; seed means 1 and 1; wins 0.5 + 1 + 0 + 1 of 4
    ("set_12", 2, 1, "1 2", "no", 2, 2, 1.0, 1.0, 1.0, 0.75, 1.0 / 0.75, 2.5 / 4),
    # K = 2: V (2 + 9 + 3 + 5) / 4 = 4.75 against (2.5 + 1) / 2; success 3 of 4; seed means
    # 5.5 and 4 (IQM of two: their mean); wins: 2 < 2.5, 9 > 1, 3 > 2.5, 5 > 1: 3 of 4
    ("set_12", 2, 2, "1 2", "no", 2, 2, 0.75, 4.75, 4.75, 1.75, 4.75 / 1.75, 0.75),
    # K = 3 (zero-shot): V (1 + 3 + 2 + 0) / 4 = 1.5 against 2; seed means 2 and 1 (IQM of two:
    # their mean); wins 0 + 1 + 0.5 + 0 of 4
    ("set_12", 2, 3, "1 2", "yes", 2, 2, 0.75, 1.5, 1.5, 2.0, 0.75, 1.5 / 4),
]


def test_a_row_per_evaluated_k_with_trained_k_and_zero_shot(tree, tmp_path):
    groups, states = report.collect(tree)
    others = [(r["algorithm"], r["K"], r["seed"], r["state"]) for r in states
              if r["state"] != "finished"]  # fmt: skip
    assert others == NOT_FINISHED and len(states) == 8
    rows = report.summarize(groups, n_resamples=200)
    keys = ("algorithm", "cell_K", "K", "trained_K", "zero_shot", "n_seeds", "n_states",
            "success", "V_mean", "V_iqm", "V_base", "V_ratio", "prob_improvement")  # fmt: skip
    assert len(rows) == len(EXPECTED)
    for row, expected in zip(rows, EXPECTED, strict=True):
        got = tuple(row[k] for k in keys)
        assert got[:7] == expected[:7]
        assert got[7:] == pytest.approx(expected[7:], abs=1e-12)
        for key in ("success", "V_mean", "V_ratio", "prob_improvement"):
            assert row[f"{key}_lo"] - 1e-12 <= row[key] <= row[f"{key}_hi"] + 1e-12


def test_report_files_hold_the_zero_shot_rows(tree, tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PathCollection

    figures = []
    monkeypatch.setattr(plt, "close", figures.append)  # keep the figures to look at them
    dest = tmp_path / "report"
    written, complete = report.write_report(tree, dest, n_resamples=100)
    assert not complete
    assert {p.name for p in written} == {"report.csv", "report.md", "cells.csv",
                                         "v_ratio_vs_K.png", "marl_eval.json",
                                         "scores.npz"}  # fmt: skip
    text = (dest / "report.csv").read_text().splitlines()
    assert text[0].startswith("algorithm,scenario,cell_K,K,trained_K,zero_shot,n_seeds,n_states")
    assert [line.split(",")[:6] for line in text[1:]] == [
        ["ppo", "iso", "1", "1", "1", "no"], ["set_12", "iso", "2", "1", "1 2", "no"],
        ["set_12", "iso", "2", "2", "1 2", "no"], ["set_12", "iso", "2", "3", "1 2", "yes"],
    ]  # fmt: skip
    assert [line.split(",")[-2] for line in text[1:]] == ["from scratch"] + [
        "warm start from planner"] * 3  # fmt: skip
    assert [line.split(",")[-1] for line in text[1:]] == ["final"] * 4  # no entry plays "best"
    md = (dest / "report.md").read_text()
    assert md.splitlines()[0].startswith("**Partial report**: 3 of 8 cells of the grid finished "
                                         "(0 failed, 0 running, 0 interrupted, 0 unfinished, "
                                         "5 missing)")  # fmt: skip
    assert "| set_12 (warm start from planner) | iso | 3 | 1 2 | yes | 2 | 2 | 75.0 [" in md
    assert "| ppo | iso | 1 | 1 | no | 1 | 2 | 100.0 [" in md
    assert "| ppo | iso | 1 | 1 | missing | never started |" in md
    # the cost: each finished cell trained 32 game steps in 90 s (its status.json)
    assert "| ppo | iso | 1 | 1 | 32 | 1.5 |" in md
    assert "| set_12 | iso | 2 | 2 | 64 | 3.0 |" in md
    assert "| set_12 | all | all | 2 | 64 | 3.0 |" in md
    cells = (dest / "cells.csv").read_text().splitlines()
    assert cells[0] == ("algorithm,scenario,K,seed,state,reason,n_states,game_steps,"
                        "train_minutes,recipe")  # fmt: skip
    assert "ppo,iso,1,0,finished,,1:2,32,1.5,from scratch" in cells
    assert "set_12,iso,2,1,finished,,1:2 2:2 3:2,32,1.5,warm start from planner" in cells
    # the figure: one line per series; filled markers at trained K, open (white) at zero-shot
    (fig,) = figures
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines() if not line.get_label()[0] == "_"}
    assert set(lines) == {"ppo", "set_12 (trained K 1 2)", "the baseline (1.0)"}
    np.testing.assert_allclose(lines["the baseline (1.0)"].get_ydata(), [1.0, 1.0])
    np.testing.assert_allclose(lines["set_12 (trained K 1 2)"].get_xdata(), [1, 2, 3])
    np.testing.assert_allclose(lines["set_12 (trained K 1 2)"].get_ydata(),
                               [1.0 / 0.75, 4.75 / 1.75, 0.75])  # fmt: skip
    white = np.array([1.0, 1.0, 1.0, 1.0])
    open_pts, filled_pts = [], []
    for coll in ax.collections:  # the scatter markers (not the bands, the paper's points)
        faces = coll.get_facecolors()
        if not isinstance(coll, PathCollection) or coll.get_label().startswith("paper"):
            continue
        for xy in coll.get_offsets():
            (open_pts if np.allclose(faces[0], white) else filled_pts).append(tuple(xy))
    np.testing.assert_allclose(open_pts, [(3.0, 0.75)])
    np.testing.assert_allclose(
        sorted(filled_pts), [(1.0, 0.8), (1.0, 1.0 / 0.75), (2.0, 4.75 / 1.75)]
    )


def test_ratio_series_keeps_a_per_k_learner_on_one_line():
    rows = [{"algorithm": "mappo", "scenario": "iso", "cell_K": k, "K": k, "trained_K": str(k),
             "zero_shot": "no"} for k in (3, 1, 5)]  # fmt: skip
    ((label, sel),) = report.ratio_series(rows, "iso")
    assert label == "mappo" and [r["K"] for r in sel] == [1, 3, 5]
    assert report.ratio_series(rows, "dir") == []


def test_ratio_figure_colours_a_learner_alike_and_lists_every_panel_s_learners(
    tmp_path, monkeypatch
):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgba

    from relay_gym.sweep import report_figures

    figures = []
    monkeypatch.setattr(plt, "close", figures.append)
    # iso has mappo and sac, dir has sac only: sac is the second colour in both panels, and
    # the legend (drawn in the dir panel) still names mappo
    rows = [{"algorithm": a, "scenario": s, "cell_K": 1, "K": 1, "trained_K": "1",
             "zero_shot": "no", "V_ratio": 0.9, "V_ratio_lo": 0.8, "V_ratio_hi": 1.0}
            for a, s in (("mappo", "iso"), ("sac", "iso"), ("sac", "dir"))]  # fmt: skip
    report_figures.plot_ratio_vs_k(rows, tmp_path / "ratio.png")
    (fig,) = figures
    iso, dir_ = fig.axes[:2]

    def colour(ax, label):
        (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
        return to_rgba(line.get_color())

    assert colour(iso, "sac") == colour(dir_, "sac") != colour(iso, "mappo")
    legend = [t.get_text() for t in dir_.get_legend().get_texts()]
    assert "mappo" in legend and "sac" in legend and legend.count("the baseline (1.0)") == 1


#: A grid of one ppo cell, K = 1, seeds 0 and 1: seed 0 finished, seed 1 evaluated but without
#: its final model (unfinished), with values that would show if it entered the export.
PPO_PLAN = {"algorithms": [{"name": "ppo", "algo": "ppo", "steps": 32, "eval_agents": []}],
            "scenarios": ["iso"], "agents": [1], "seeds": [0, 1],
            "eval": {"n_states": 2, "seed": 0}}  # fmt: skip
PPO_TWO_SEEDS = {1: ([1.2, 2.5], [1.0, 0.5], [{0: (0.5, 1), 1: (0.7, 1)},
                                              {0: (9.0, 0), 1: (9.0, 0)}])}  # fmt: skip


def test_interop_files_hold_the_finished_cells_only(tmp_path, capsys):
    from relay_gym.evaluation.interop import load_scores
    from relay_gym.sweep.cli import report_main

    out = tmp_path / "out"
    _cell(out, "ppo", 1, PPO_TWO_SEEDS, None)
    (out / "ppo" / "iso" / "1" / "1" / "final_model.zip").unlink()  # seed 1: not finished
    (out / "sweep.json").write_text(json.dumps({"plan": PPO_PLAN}))
    assert report_main([str(out), "--no-figures", "--bootstrap", "20"]) == 1  # partial
    states = {r["seed"]: r["state"] for r in report.collect(out)[1]}
    assert states[0] == "finished" and states[1] != "finished"
    data = json.loads((out / "report" / "marl_eval.json").read_text())
    assert list(data) == ["relay_gym"] and list(data["relay_gym"]) == ["iso_k1"]
    assert list(data["relay_gym"]["iso_k1"]) == ["ppo"]
    (run,) = data["relay_gym"]["iso_k1"]["ppo"].values()  # seed 0 alone
    # seed 0: V 0.5, 0.7, both successes; the baseline's mean V (1.0 + 0.5) / 2 = 0.75
    expected = {"value": [0.5, 0.7], "success": [1.0, 1.0],
                "value_over_baseline": [0.5 / 0.75, 0.7 / 0.75]}  # fmt: skip
    assert run["step_0"]["step_count"] == 32
    for metrics in (run["step_0"], run["absolute_metrics"]):
        for key, values in expected.items():
            assert metrics[key] == pytest.approx(values, abs=1e-12)
    tasks, scores = load_scores(out / "report" / "scores.npz")
    assert tasks == ["iso_k1"] and set(scores) == {"V_ratio", "success"}
    np.testing.assert_allclose(scores["V_ratio"]["ppo"], [[0.6 / 0.75]])  # one run, one task
    np.testing.assert_allclose(scores["success"]["ppo"], [[1.0]])


def test_plots_without_rliable_say_so_in_one_line(tree, capsys, monkeypatch):
    from relay_gym.sweep import report_interop
    from relay_gym.sweep.cli import report_main

    monkeypatch.setattr(report_interop, "rliable_installed", lambda: False)
    assert report_main([str(tree), "--no-figures", "--bootstrap", "20", "--plots"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "relay-sweep report: " + report_interop.RLIABLE_MISSING
    assert "pip install" in err[0]
    assert (tree / "report" / "scores.npz").is_file()
    assert not (tree / "report" / "performance_profile.png").exists()


def test_cells_of_one_name_played_at_the_same_k_are_learners_of_their_own(tmp_path):
    from relay_gym.sweep.report_groups import Group
    from relay_gym.sweep.report_interop import runs_of_groups

    def group(cell_K: int, K: int, V: list[float]) -> Group:
        return Group(name="set", scenario="iso", K=K, cell_K=cell_K, trained_K=(cell_K,),
                     seeds=[0], runs=[tmp_path / "none"], idx=np.array([0, 1]),
                     R=np.array([1.5, 2.5]), V=np.array([V]), success=np.array([[1.0, 0.0]]),
                     V_base=np.array([1.0, 3.0]))  # fmt: skip

    runs = runs_of_groups([group(1, 1, [2.0, 2.0]), group(1, 2, [1.0, 1.0]),
                           group(2, 2, [4.0, 0.0])])  # fmt: skip
    got = {(r.learner, r.task): r.V_ratio for r in runs}
    # mean V over the baseline's mean V (1 + 3) / 2 = 2: 2 / 2, 1 / 2, 2 / 2
    assert got == pytest.approx({("set (cell K 1)", "iso_k1"): 1.0,
                                 ("set (cell K 1)", "iso_k2"): 0.5,
                                 ("set (cell K 2)", "iso_k2"): 1.0})  # fmt: skip
    assert {r.game_steps for r in runs} == {0}  # no status.json
    (alone,) = runs_of_groups([group(2, 2, [4.0, 0.0])])
    assert alone.learner == "set" and alone.run == "0" and alone.success_rate == 0.5
