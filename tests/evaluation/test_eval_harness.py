"""The evaluation harness through ``relay-eval``: SB3 model files and entry points end to end,
the paired per-state columns and summary against values recomputed from the rows, the baseline
fallback, refusals of mixed configurations, resume, and every ``relay-eval plot`` figure."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from relay_gym.core.config import RelayConfig
from relay_gym.core.rollout import rollout
from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation import runner
from relay_gym.evaluation.states import evaluation_states

pytest.importorskip("stable_baselines3")
from stable_baselines3 import PPO  # noqa: E402

from relay_gym.envs.sb3_vec_env import slot_vec_env  # noqa: E402
from relay_gym.models.sb3 import load_sb3_policy, save_sb3_model  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
ENTRY = "tests.entry_point_policies:make_east"  # every drone moves +x at full speed


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _lines(path: Path) -> list[str]:
    return sorted(path.read_text().splitlines()[1:])


def _train_tiny(path: Path, seed: int) -> Path:
    """A PPO model for K = 2, iso (slot view, local observations, discrete actions), trained for
    256 slot steps and saved with its metadata."""
    cfg = RelayConfig(n_agents=2, horizon_factor=1.0)
    venv = slot_vec_env(4, config=cfg, action_type="discrete", observation="local", seed=seed)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=16,
        batch_size=32,
        n_epochs=1,
        seed=seed,
        policy_kwargs={"net_arch": [16]},
        device="cpu",
    )
    model.learn(total_timesteps=256)
    return save_sb3_model(model, path, venv, extra={"total_timesteps": 256})


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory) -> Path:
    return _train_tiny(tmp_path_factory.mktemp("models") / "tiny_K2.zip", seed=0)


def _run(*args: str) -> int:
    return eval_cli.main([*args, "--no-progress", "--bootstrap", "200"])


# ---------------------------------------------------------------------- policies end to end
def test_sb3_model_and_entry_point_end_to_end(tmp_path, tiny_model) -> None:
    out = tmp_path / "run"
    model = str(tiny_model)
    assert (
        _run(
            "--policy",
            "passive",
            model,
            ENTRY,
            "--scenario",
            "iso",
            "--agents",
            "2",
            "--n-states",
            "40",
            "--out",
            str(out),
            "--workers",
            "1",
        )
        == 0
    )
    rows = _rows(out / "results.csv")
    # the baseline is added (first) so that every policy is paired with it
    labels = ["baseline", "passive", model, ENTRY]
    assert sorted({r["policy"] for r in rows}) == sorted(labels)
    assert len(rows) == 4 * 40
    # the model's rows are what the model file, loaded by hand, plays on the same fixed states
    cfg = RelayConfig(n_agents=2)  # iso, C_time = 1.5: the harness's evaluation game
    idx, states = evaluation_states(cfg, 40)
    ref = rollout(load_sb3_policy(tiny_model, cfg), cfg, states)
    mine = sorted((r for r in rows if r["policy"] == model), key=lambda r: int(r["idx"]))
    assert [int(r["idx"]) for r in mine] == idx.tolist()
    np.testing.assert_array_equal([r["success"] == "1" for r in mine], ref["success"])
    np.testing.assert_array_equal([int(r["T_del"]) for r in mine], ref["T_del"])
    np.testing.assert_array_equal([float(r["V"]) for r in mine], ref["V"])  # repr: exact
    np.testing.assert_array_equal([float(r["D_tot"]) for r in mine], ref["D_tot"])
    # the entry point: every drone flies +x at sigma_p = 0.2 R_com per step until the episode
    # ends, so D_tot = 0.2 * K * (steps played) = 0.4 T_del for every state
    east = [r for r in rows if r["policy"] == ENTRY]
    for r in east:
        assert float(r["D_tot"]) == pytest.approx(0.4 * int(r["T_del"]), rel=1e-9)
    run = json.loads((out / "run.json").read_text())
    spec = run["policies"][model]
    assert spec["kind"] == "sb3 model" and spec["path"] == str(tiny_model.resolve())
    assert len(spec["sha256"]) == 64 and spec["meta_sha256"]
    assert run["policies"][ENTRY] == {"kind": "entry point", "spec": ENTRY}
    summary = _rows(out / "summary.csv")
    assert [s["policy"] for s in summary] == labels


def test_stochastic_model_actions_are_seeded_per_chunk(tmp_path, tiny_model) -> None:
    out = tmp_path / "run"
    model = str(tiny_model)
    argv = ["--policy", model, "--stochastic", "--scenario", "iso", "--agents", "2",
            "--n-states", "40", "--no-baseline", "--policy-seed", "7"]  # fmt: skip
    assert _run(*argv, "--out", str(out)) == 0
    rows = sorted(_rows(out / "results.csv"), key=lambda r: int(r["idx"]))
    # one chunk (40 < 500 states): sampled with the seed of the chunk starting at state 0
    cfg = RelayConfig(n_agents=2)
    _, states = evaluation_states(cfg, 40)
    seed = runner.chunk_seed(7, "iso", 2, 0)
    ref = rollout(load_sb3_policy(tiny_model, cfg, deterministic=False, seed=seed), cfg, states)
    np.testing.assert_array_equal([float(r["V"]) for r in rows], ref["V"])
    greedy = rollout(load_sb3_policy(tiny_model, cfg), cfg, states)
    assert not np.array_equal(ref["V"], greedy["V"])  # sampling changes some episodes
    assert json.loads((out / "run.json").read_text())["identity"]["deterministic"] is False


def test_model_for_another_k_is_refused_before_anything_is_written(tmp_path, tiny_model, capsys):
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        _run("--policy", str(tiny_model), "--agents", "3", "--scenario", "iso", "--out", str(out))
    assert exc.value.code == 2
    assert "trained for K=2, requested K=3" in capsys.readouterr().err
    assert not out.exists()


def test_console_script_with_pool_model_entry_point_and_fallback(tmp_path, tiny_model) -> None:
    """The issue's command line through the installed script, two worker processes; the same
    rows as in-process with one worker."""
    script = Path(sys.executable).parent / "relay-eval"
    if not script.exists():
        pytest.skip("the relay-eval console script is not installed in this environment")
    args = [
        "--policy",
        "baseline",
        "passive",
        str(tiny_model),
        ENTRY,
        "--fallback",
        "baseline",
        "--scenario",
        "iso",
        "--agents",
        "2",
        "--n-states",
        "12",
        "--no-progress",
        "--bootstrap",
        "100",
    ]
    env = dict(os.environ, PYTHONPATH=str(REPO))  # the workers import tests.entry_point_policies
    pooled = tmp_path / "pool"
    done = subprocess.run(
        [str(script), *args, "--workers", "2", "--out", str(pooled)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    assert "played 84 episodes" in done.stdout  # 12 x (baseline + 3 policies x 2 labels)
    one = tmp_path / "one"
    assert eval_cli.main([*args, "--workers", "1", "--out", str(one)]) == 0
    assert _lines(pooled / "results.csv") == _lines(one / "results.csv")


# ---------------------------------------------------------------------- paired columns
def test_paired_csv_and_summary_against_the_rows(tmp_path) -> None:
    out = tmp_path / "run"
    assert (
        _run(
            "--policy",
            "random",
            "passive",
            "--scenario",
            "iso",
            "dir-jam",
            "--agents",
            "1",
            "2",
            "--n-states",
            "30",
            "--out",
            str(out),
        )
        == 0
    )
    rows = _rows(out / "results.csv")
    base = {(r["scenario"], r["K"], r["idx"]): r for r in rows if r["policy"] == "baseline"}
    paired = _rows(out / "results_paired.csv")
    assert list(paired[0])[:10] + ["recipe"] == list(rows[0])  # the recipe last in both
    assert list(paired[0])[10:] == [
        "success_base",
        "V_base",
        "T_del_base",
        "D_tot_base",
        "dV",
        "dT_del",
        "dD_tot",
        "recipe",
    ]
    assert {p["recipe"] for p in paired} == {""}  # no model among the policies
    assert sorted(tuple(p[c] for c in rows[0]) for p in paired) == sorted(
        tuple(r.values()) for r in rows
    )
    for p in paired:
        b = base[(p["scenario"], p["K"], p["idx"])]
        assert float(p["success_base"]) == float(b["success"])
        for m in ("V", "T_del", "D_tot"):
            assert float(p[f"{m}_base"]) == float(b[m])
            assert float(p[f"d{m}"]) == pytest.approx(float(p[m]) - float(b[m]), abs=1e-12)
    # the summary's paired figures, recomputed from the rows
    summary = {(s["scenario"], s["K"], s["policy"]): s for s in _rows(out / "summary.csv")}
    assert len(summary) == 2 * 2 * 3
    for (scenario, K, policy), s in summary.items():
        mine = [r for r in rows if (r["scenario"], r["K"], r["policy"]) == (scenario, K, policy)]
        pairs = [(r, base[(scenario, K, r["idx"])]) for r in mine]
        v = np.array([float(r["V"]) for r in mine])
        dv = np.array([float(r["V"]) - float(b["V"]) for r, b in pairs])
        ok = [r["success"] == "1" for r in mine]
        both = [(r, b) for r, b in pairs if r["success"] == "1" and b["success"] == "1"]
        assert int(s["n"]) == int(s["n_paired"]) == 30
        assert float(s["success_rate"]) == pytest.approx(np.mean(ok))
        assert float(s["V_mean"]) == pytest.approx(v.mean())
        assert float(s["V_median"]) == pytest.approx(np.median(v))
        assert float(s["dV_mean"]) == pytest.approx(dv.mean())
        if both:
            dt = [int(r["T_del"]) - int(b["T_del"]) for r, b in both]
            assert float(s["dT_del_mean"]) == pytest.approx(np.mean(dt))
        assert float(s["win_share"]) == pytest.approx(np.mean(dv > 0))
        assert float(s["tie_share"]) == pytest.approx(np.mean(dv == 0))
        # every interval holds its estimate (a percentile bootstrap of the mean need not, in
        # principle, but with 30 states it does by a wide margin)
        for col in ("success_rate", "V_mean", "D_tot_mean", "dV_mean"):
            assert float(s[f"{col}_lo"]) <= float(s[col]) <= float(s[f"{col}_hi"])
    # the baseline paired with itself: differences 0, all ties
    for (_, _, policy), s in summary.items():
        if policy == "baseline":
            assert float(s["dV_mean"]) == 0.0 and float(s["tie_share"]) == 1.0


# ---------------------------------------------------------------------- fallback
def test_fallback_turns_passive_into_full_success(tmp_path) -> None:
    out, alone = tmp_path / "fb", tmp_path / "alone"
    common = ["--policy", "passive", "--scenario", "iso-jam", "--agents", "2", "--n-states", "25"]
    assert _run(*common, "--fallback", "baseline", "--out", str(out)) == 0
    assert _run(*common, "--out", str(alone)) == 0
    rows = _rows(out / "results.csv")
    assert sorted({r["policy"] for r in rows}) == ["baseline", "passive", "passive+fallback"]
    own = {r["idx"]: r for r in rows if r["policy"] == "passive"}
    fb = {r["idx"]: r for r in rows if r["policy"] == "passive+fallback"}
    # the own rows are those of a run without the fallback
    without = {r["idx"]: r for r in _rows(alone / "results.csv") if r["policy"] == "passive"}
    assert own == without
    assert sum(r["success"] == "0" for r in own.values()) > 10  # standing still mostly fails
    T_max = RelayConfig(n_agents=2, jammer=True).max_steps
    for i, r in fb.items():
        assert r["success"] == "1" and int(r["T_del"]) <= T_max  # baseline-level success
        if own[i]["success"] == "1":
            assert r == {**own[i], "policy": "passive+fallback"}  # a delivering state unchanged
    summary = {s["policy"]: s for s in _rows(out / "summary.csv")}
    assert float(summary["passive+fallback"]["success_rate"]) == 1.0
    assert float(summary["passive"]["success_rate"]) < 0.6


# ---------------------------------------------------------------------- refusals
def test_refuses_to_mix_configurations(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    common = [
        "--policy",
        "passive",
        "--scenario",
        "iso",
        "--agents",
        "1",
        "--n-states",
        "10",
        "--out",
        str(out),
    ]
    assert _run(*common, "--fallback", "baseline") == 0
    before = (out / "results.csv").read_text()
    for other, word in (
        (["--stochastic", "--fallback", "baseline"], "deterministic"),
        ([], "fallback"),
    ):
        capsys.readouterr()
        with pytest.raises(SystemExit) as exc:
            _run(*common, *other)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert "another configuration" in err and word in err
    assert (out / "results.csv").read_text() == before
    # the same configuration may add policies
    assert _run(*common, "--fallback", "baseline", "--policy", "random") == 0


def test_refuses_a_changed_model_file(tmp_path, tiny_model, capsys) -> None:
    path = tmp_path / "m.zip"
    path.write_bytes(tiny_model.read_bytes())
    (tmp_path / "m.meta.json").write_bytes(tiny_model.with_suffix(".meta.json").read_bytes())
    out = tmp_path / "run"
    common = [
        "--policy",
        str(path),
        "--scenario",
        "iso",
        "--agents",
        "2",
        "--n-states",
        "5",
        "--out",
        str(out),
    ]
    assert _run(*common) == 0
    _train_tiny(path, seed=1)  # retrained under the same name
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        _run(*common)
    assert exc.value.code == 2
    assert f"policy '{path}' stood for" in capsys.readouterr().err


# ---------------------------------------------------------------------- resume
def test_resume_after_a_cut_inside_the_fallback_rows(tmp_path, monkeypatch) -> None:
    argv = [
        "--policy",
        "passive",
        "--fallback",
        "baseline",
        "--scenario",
        "iso",
        "--agents",
        "2",
        "--n-states",
        "1100",
        "--workers",
        "1",
    ]
    ref = tmp_path / "ref"
    assert _run(*argv, "--out", str(ref)) == 0
    # chunks of 500: baseline 0, 500, 1000 (1,100 rows), then passive 0, 500, 1000, each chunk
    # writing its own rows and then its +fallback rows
    text = (ref / "results.csv").read_text().splitlines(keepends=True)
    assert len(text) == 1 + 1100 + 2 * 1100
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "run.json").write_text((ref / "run.json").read_text())
    # keep the header, the baseline, passive chunk 0 (own and fallback), passive chunk 500's own
    # rows and 250 of its fallback rows, and half a line
    keep = 1 + 1100 + 1000 + 500 + 250
    (cut / "results.csv").write_text("".join(text[:keep]) + text[keep][:17])
    played = []
    real = runner.play_chunk

    def counting(chunk):
        played.append((chunk.policy, int(chunk.idx[0])))
        return real(chunk)

    monkeypatch.setattr(runner, "play_chunk", counting)
    assert _run(*argv, "--out", str(cut)) == 0
    assert played == [("passive", 500), ("passive", 1000)]
    assert _lines(cut / "results.csv") == _lines(ref / "results.csv")
    assert (cut / "summary.csv").read_text() == (ref / "summary.csv").read_text()


# ---------------------------------------------------------------------- figures
def _figure_files(paths: list[Path]) -> None:
    for p in paths:
        assert p.exists() and p.stat().st_size > 1000, p
        magic = {".png": b"\x89PNG", ".pdf": b"%PDF", ".gif": b"GIF8"}[p.suffix]
        assert p.read_bytes()[:4] == magic, p


def test_every_plot_command_writes_its_files(tmp_path, tiny_model, capsys) -> None:
    out = tmp_path / "run"
    assert (
        _run(
            "--policy",
            "passive",
            "--scenario",
            "iso",
            "--agents",
            "2",
            "--n-states",
            "20",
            "--out",
            str(out),
        )
        == 0
    )
    f = tmp_path / "fig"
    commands = {
        "paired": (
            [
                "--results",
                str(out / "results.csv"),
                "--policy",
                "passive",
                "--out",
                str(f / "paired"),
            ],
            [f / f"paired_{m}.{e}" for m in ("V", "T_del", "D_tot") for e in ("png", "pdf")],
        ),
        "trajectories": (
            [
                "--policy",
                "baseline",
                str(tiny_model),
                "--agents",
                "2",
                "--states",
                "0",
                "3",
                "--out",
                str(f / "traj"),
            ],
            [f / "traj.png", f / "traj.pdf"],
        ),
        "histograms": (
            ["--agents", "2", "3", "--n-states", "20", "--out", str(f / "hist")],
            [f / "hist.png", f / "hist.pdf"],
        ),
        "budget": (
            ["--agents", "1", "3", "--sources", "table", "--out", str(f / "budget")],
            [f / "budget.png", f / "budget.pdf"],
        ),
        "gif": (
            [
                "--policy",
                "baseline",
                "--scenario",
                "dir-jam",
                "--agents",
                "2",
                "--fps",
                "2",
                "--out",
                str(f / "ep.gif"),
            ],
            [f / "ep.gif"],
        ),
    }
    assert set(commands) == set(eval_cli.PLOT_FIGURES)
    for figure, (args, files) in commands.items():
        assert eval_cli.main(["plot", figure, *args]) == 0, figure
        _figure_files(files)
        printed = capsys.readouterr().out
        assert all(f"relay-eval plot: wrote {p}" in printed for p in files), figure


def test_plot_help(capsys) -> None:
    for argv, words in (
        (["plot", "--help"], eval_cli.PLOT_FIGURES),
        (["plot", "paired", "--help"], ("--results", "--policy", "--baseline")),
        (["plot", "gif", "--help"], ("--state", "--fps", "--stochastic")),
    ):
        with pytest.raises(SystemExit) as exc:
            eval_cli.main(argv)
        assert exc.value.code == 0
        text = capsys.readouterr().out
        assert all(w in text for w in words), (argv, words)
