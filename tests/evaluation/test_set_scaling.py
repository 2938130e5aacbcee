"""Scaling figure rows by hand, the paper's points from SPEC.md, the plot command, and relay-eval
playing one set model at K it never saw."""

from __future__ import annotations

import math

import numpy as np
import pytest

from relay_gym.evaluation.paper_results import paper_points
from relay_gym.evaluation.results import RESULT_COLUMNS, read_results
from relay_gym.evaluation.scaling import scaling_rows

# (idx, K, scenario, policy, R, success, T_del, D_tot, V, budget)
ROWS = [
    (0, 3, "iso", "baseline", 4.0, 1, 20, 3.0, 2.0, 2.0),
    (1, 3, "iso", "baseline", 4.0, 1, 20, 3.0, 4.0, 2.0),
    (2, 3, "iso", "baseline", 4.0, 1, 20, 3.0, 6.0, 2.0),  # no policy row: not paired
    (0, 3, "iso", "m", 4.0, 1, 20, 3.0, 1.5, 2.0),
    (1, 3, "iso", "m", 4.0, 0, 52, 3.0, 3.0, 2.0),
    (0, 7, "iso", "baseline", 9.0, 1, 40, 9.0, 5.0, 6.0),
    (0, 7, "iso", "m", 9.0, 1, 40, 9.0, 5.5, 6.0),
    (0, 9, "iso", "m", 9.0, 1, 40, 9.0, 5.5, 6.0),  # no baseline at K = 9: left out
    (0, 3, "iso-jam", "m", 4.0, 1, 20, 3.0, 9.0, 2.0),  # another scenario
    (0, 3, "iso-jam", "baseline", 4.0, 1, 20, 3.0, 1.0, 2.0),
]


def _write(path) -> None:
    lines = [",".join(RESULT_COLUMNS)] + [",".join(map(str, r)) for r in ROWS]
    path.write_text("\n".join(lines) + "\n")


def test_rows_are_paired_by_state(tmp_path) -> None:
    _write(tmp_path / "results.csv")
    rows = scaling_rows(read_results(tmp_path / "results.csv"), ["m"], "iso")
    assert [(r["K"], r["n"]) for r in rows] == [(3, 2), (7, 1)]
    # K = 3: policy (1.5 + 3) / 2 = 2.25 over baseline (2 + 4) / 2 = 3 on states 0, 1
    assert rows[0]["V_ratio"] == pytest.approx(0.75)
    assert rows[0]["success"] == pytest.approx(0.5)
    assert rows[0]["baseline_V_mean"] == pytest.approx(3.0)
    assert rows[1]["V_ratio"] == pytest.approx(1.1)


def test_paper_points_from_spec_table() -> None:
    pts = paper_points("iso")
    v, s = pts["MAPPO"][1]
    assert v == pytest.approx(0.849 / 0.878) and s == pytest.approx(0.996)
    assert pts["MADDPG"][9][0] == pytest.approx(0.315 / 8.644)
    assert sorted(paper_points("dir")["MAPPO"]) == [3, 5, 7]
    assert math.isclose(paper_points("dir-jam")["MAPPO"][7][0], 4.663 / 5.595)


def test_plot_scaling_command(tmp_path) -> None:
    from relay_gym.evaluation.plot_cli import plot_main

    _write(tmp_path / "results.csv")
    stem = tmp_path / "fig" / "scaling"
    argv = ["scaling", "--results", str(tmp_path / "results.csv"), "--policy", "m",
            "--trained", "3", "--out", str(stem)]  # fmt: skip
    assert plot_main(argv) == 0
    assert (tmp_path / "fig" / "scaling.png").stat().st_size > 0
    assert (tmp_path / "fig" / "scaling.pdf").stat().st_size > 0
    with pytest.raises(SystemExit):
        plot_main(["scaling", "--results", str(tmp_path / "results.csv"), "--policy", "zz"])


def test_relay_eval_plays_a_set_model_at_unseen_k(tmp_path, monkeypatch) -> None:
    torch = pytest.importorskip("torch")
    from relay_gym.core.config import RelayConfig
    from relay_gym.evaluation.cli import main
    from relay_gym.models.networks import SetActor, SetArch
    from relay_gym.models.set_model import save_set_model

    torch.manual_seed(0)
    actor = SetActor(SetArch(jammer=False, directional=False, hidden=8, embed=8))
    model = save_set_model(
        actor, tmp_path / "m", config=RelayConfig(n_agents=3), n_agents_seen=[3],
        frames_per_k={3: 0},
    )  # fmt: skip
    monkeypatch.setenv("RELAY_SET_MODEL", str(model))
    label = "relay_gym.models.set_model:from_env"
    out = tmp_path / "eval"
    argv = ["--policy", label, "--agents", "2", "5", "--scenario", "iso", "--n-states", "3",
            "--out", str(out), "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    res = read_results(out / "results.csv")
    mine = res["policy"] == label
    assert sorted(set(res["K"][mine].tolist())) == [2, 5]
    assert np.count_nonzero(mine) == 6


def test_study_cell_targets_from_the_published_table() -> None:
    from relay_gym.evaluation.paper_results import cell_target, zero_shot_target

    # MAPPO iso K = 3: the paper's V 1.650 and its 99.2 % capped at 98 %
    assert cell_target("mappo", "iso", 3, 1.7)[:2] == (98.0, 1.650)
    # MAPPO iso K = 9: 93.2 % is below 98 %, so the bar is 93.2 %
    assert cell_target("mappo", "iso", 9, 8.0)[:2] == (93.2, 7.009)
    # MADDPG iso-jam K = 1: 84.3 % and V 0.533
    assert cell_target("maddpg", "iso-jam", 1, 0.7)[:2] == (84.3, 0.533)
    # no figure: MAPPO iso-jam K = 3 98 % and 0.85 x 1.455; SAC and PPO 95 %
    least, v, _ = cell_target("mappo", "iso-jam", 3, 1.455)
    assert (least, v) == (98.0, pytest.approx(1.23675))
    assert cell_target("sac", "iso", 1, 0.9)[:2] == (95.0, pytest.approx(0.765))
    assert cell_target("ppo", "iso", 3, 2.0)[0] == 95.0
    # one team-size-invariant MAPPO policy is held to MAPPO's figure at each K it trained on
    assert cell_target("set-mappo", "iso", 7, 5.7)[:2] == (98.0, 5.335)
    assert cell_target("set-mappo", "dir", 9, 8.8)[:2] == (98.0, pytest.approx(0.85 * 8.8))
    # and, at a K it never trained on, to 95 % and 0.8 x the baseline's V
    assert zero_shot_target(10.0)[:2] == (95.0, pytest.approx(8.0))
