"""Each figure function writes non-empty files (small inputs); bad input is refused."""

from __future__ import annotations

import numpy as np
import pytest

from relay_gym.core.config import RelayConfig
from relay_gym.core.policy import PassivePolicy, RandomPolicy
from relay_gym.evaluation import figures as F
from relay_gym.evaluation.plot_cli import plot_main
from relay_gym.evaluation.states import sample_states


def _results() -> dict[str, np.ndarray]:
    """Hand-made per-state results: baseline and "p" on 4 states of K = 1 and K = 2, iso."""
    rows = []
    for K, T_max in ((1, 58), (2, 68)):
        for i in range(4):
            rows.append((i, K, "iso", "baseline", K + i, 1, 10 + i, 1.0 + i, 0.5 + 0.1 * i))
            ok = i != 3
            rows.append((i, K, "iso", "p", K + i, int(ok), 8 + i if ok else T_max, 2.0, 0.4 * i))
    cols = list(zip(*rows, strict=True))
    names = ("idx", "K", "scenario", "policy", "R", "success", "T_del", "D_tot", "V")
    out = {n: np.array(c) for n, c in zip(names, cols, strict=True)}
    out["success"] = out["success"].astype(bool)
    return out


def _non_empty(paths) -> None:
    assert paths
    for p in paths:
        assert p.exists() and p.stat().st_size > 1000, p


def test_paired(tmp_path) -> None:
    paths = F.plot_paired(_results(), tmp_path / "cmp", "p")
    # one figure per metric, each as PNG and PDF
    assert sorted(p.name for p in paths) == sorted(
        f"cmp_{m}.{f}" for m in ("V", "T_del", "D_tot") for f in ("png", "pdf")
    )
    _non_empty(paths)
    with pytest.raises(ValueError, match="no rows of policy 'q'"):
        F.plot_paired(_results(), tmp_path / "x", "q")
    with pytest.raises(ValueError, match="metrics"):
        F.plot_paired(_results(), tmp_path / "x", "p", metrics=["speed"])


def test_trajectories_and_gif(tmp_path) -> None:
    cfg = RelayConfig(n_agents=2, jammer=True, directional=True, horizon_factor=0.3)
    states = sample_states(cfg, 2, 0)
    policies = {"passive": PassivePolicy(), "random": RandomPolicy(0)}
    _non_empty(F.plot_trajectories(cfg, states, policies, tmp_path / "traj"))
    gif = F.animate_episode(cfg, states.subset(0), RandomPolicy(1), tmp_path / "ep.gif", fps=2)
    assert gif.read_bytes()[:6] == b"GIF89a"
    # T_max = ceil(0.3 * 45) = 14 steps: frames t = 0..14, then the last held for fps = 2
    # frames (Pillow may merge those identical frames into one longer one)
    from PIL import Image

    assert Image.open(gif).n_frames in (15, 17)
    with pytest.raises(ValueError, match="expected 1"):
        F.animate_episode(cfg, states, PassivePolicy(), tmp_path / "two.gif")


def test_recording_matches_the_engine_rules() -> None:
    # one drone moving east at sigma_p = 0.2 per step: x after t steps is x0 + 0.2 t
    cfg = RelayConfig(n_agents=1, horizon_factor=0.2)  # T_max = ceil(0.2 * 39) = 8
    states = sample_states(cfg, 1, 2)

    class East(PassivePolicy):
        def act_batch(self, engine):
            a = np.zeros((engine.n_envs, 1, 2))
            a[..., 0] = 1.0
            return a

    rec = F.record_episodes(East(), cfg, states)
    end = int(rec.end[0])
    x0 = states.agent_pos[0, 0, 0]
    np.testing.assert_allclose(rec.positions[:, 0, 0, 0], x0 + 0.2 * np.arange(end + 1))
    assert rec.trace(0, 3).positions.shape == (4, 1, 2)


def test_value_histograms_and_budget(tmp_path) -> None:
    rng = np.random.default_rng(0)
    values = {2: rng.normal(1.2, 0.2, 200), 10: rng.normal(10.5, 1.0, 200)}
    _non_empty(F.plot_value_histograms(values, tmp_path / "hist"))
    _non_empty(F.plot_budget([1, 3, 21], tmp_path / "budget", sources=("table",)))
    with pytest.raises(ValueError, match="sources"):
        F.plot_budget([1], tmp_path / "b", sources=("guess",))


def test_plot_command(tmp_path, capsys) -> None:
    from relay_gym.evaluation.results import RESULT_COLUMNS

    res = _results()
    csv = tmp_path / "results.csv"
    lines = [",".join(RESULT_COLUMNS)]
    for j in range(res["idx"].shape[0]):
        row = [res[c][j] if c != "budget" else 1.0 for c in RESULT_COLUMNS]
        row[RESULT_COLUMNS.index("success")] = int(row[RESULT_COLUMNS.index("success")])
        lines.append(",".join(str(v) for v in row))
    csv.write_text("\n".join(lines) + "\n")
    assert plot_main(["paired", "--results", str(csv), "--policy", "p"]) == 0
    _non_empty([tmp_path / "paired_p_V.png", tmp_path / "paired_p_D_tot.pdf"])
    out = tmp_path / "b"
    assert plot_main(["budget", "--agents", "2", "--sources", "table", "--out", str(out)]) == 0
    _non_empty([tmp_path / "b.png"])
    with pytest.raises(SystemExit) as exc:
        plot_main(["gif", "--policy", "no_such_module_xyz:make"])
    assert exc.value.code == 2
    assert "cannot import module" in capsys.readouterr().err
