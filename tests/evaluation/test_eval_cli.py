"""relay-eval end to end: hand-checked results, summary, resume after interruption, refusals."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation import runner
from relay_gym.evaluation.states import relay_gym_header


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _hand_states(path):
    """Two K = 1 states, by hand (relay-gym format):

    idx 10: R = 2, drone at (1, 0), phi = 0. Step 1: the sender reaches the drone at distance 1
      (SINR 1/1 = 1 >= threshold) but not the receiver (1/4). Step 2: the drone reaches the
      receiver at distance 1 -> delivered at T = 2, with nothing moved (D_tot = 0). Directional:
      the drone's antenna points at the receiver, gain |1 + e^0| = 2, same hops.
    idx 11: R = 3, drone at (1.5, 5): out of range of both bases, never delivered: T_del = T_max
      = ceil(1.5 * ((1.1 * 5 + 2) / 0.2 + 1)) = ceil(57.75) = 58, V = 0, D_tot = 0.
    Jammer parked far away with no motion (unused in these scenarios).
    """
    path.write_text(
        ",".join(relay_gym_header(1)) + "\n"
        "10,1,2.0,1.0,0.0,0.0,1.0,100.0,0.0,0.0\n"
        "11,1,3.0,1.5,5.0,0.0,1.0,100.0,0.0,0.0\n"
    )


# SPEC.md's budget table, K = 1: budget(R) = a R^2 + b R + c
A1, B1, C1 = 0.008064426708540176, 0.24227644166893686, 0.447558811375325


def test_passive_on_hand_states(tmp_path, capsys):
    states = tmp_path / "hand.csv"
    _hand_states(states)
    out = tmp_path / "run"
    argv = ["--policy", "passive", "--scenario", "iso", "dir", "--states", str(states),
            "--no-baseline"]  # fmt: skip
    assert eval_cli.main(argv + ["--out", str(out), "--no-progress", "--markdown"]) == 0
    rows = _read_csv(out / "results.csv")
    assert list(rows[0]) == ["idx", "K", "scenario", "policy", "R", "success", "T_del", "D_tot",
                             "V", "budget", "recipe"]  # fmt: skip
    assert {r["recipe"] for r in rows} == {""}  # passive is no model: no recipe, as in summary
    assert len(rows) == 4
    budget2 = A1 * 4 + B1 * 2 + C1  # = 0.96436940...
    budget3 = A1 * 9 + B1 * 3 + C1
    by_key = {(r["scenario"], int(r["idx"])): r for r in rows}
    for scenario in ("iso", "dir"):
        ok, bad = by_key[(scenario, 10)], by_key[(scenario, 11)]
        assert (ok["K"], ok["policy"], ok["success"], ok["T_del"]) == ("1", "passive", "1", "2")
        assert float(ok["R"]) == 2.0 and float(ok["D_tot"]) == 0.0
        assert float(ok["budget"]) == pytest.approx(budget2, rel=1e-12)
        assert float(ok["V"]) == pytest.approx(0.99**2 * budget2, rel=1e-12)
        assert (bad["success"], bad["T_del"]) == ("0", "58")
        assert float(bad["V"]) == 0.0 and float(bad["D_tot"]) == 0.0
        assert float(bad["budget"]) == pytest.approx(budget3, rel=1e-12)
    summary = _read_csv(out / "summary.csv")
    assert [(s["scenario"], s["K"], s["policy"], s["n"]) for s in summary] == [
        ("iso", "1", "passive", "2"),
        ("dir", "1", "passive", "2"),
    ]
    for s in summary:
        assert float(s["success_rate"]) == 0.5
        # two values, 0.99^2 budget(2) and 0: mean = median = half the first
        assert float(s["V_mean"]) == pytest.approx(0.5 * 0.99**2 * budget2, rel=1e-12)
        assert float(s["V_median"]) == pytest.approx(0.5 * 0.99**2 * budget2, rel=1e-12)
        assert float(s["T_del_mean"]) == 2.0  # over the delivered states only
        assert float(s["D_tot_mean"]) == 0.0
        # R = 2 and R = 3 fall in different R-bins of K = 1 ([2, 3) and [3, 4)), so the
        # stratified bootstrap redraws each state from a stratum of one: zero-width intervals
        assert float(s["V_mean_lo"]) == float(s["V_mean_hi"]) == float(s["V_mean"])
        assert float(s["success_rate_lo"]) == float(s["success_rate_hi"]) == 0.5
        # --no-baseline: nothing to pair with
        assert s["n_paired"] == "0" and s["dV_mean"] == "nan"
    printed = capsys.readouterr().out
    assert "50.0 [50.0, 50.0]" in printed and str(out / "results.csv") in printed
    v = f"{0.5 * 0.99**2 * budget2:.3f}"
    line = f"| dir | 1 | passive | 2 | 50.0 [50.0, 50.0] | {v} [{v}, {v}] | {v} | 2.0 | 0.00 |"
    assert line + " - | - |" in printed  # no baseline: no difference, no win share
    run = json.loads((out / "run.json").read_text())
    assert run["identity"]["states"]["source"] == "file"
    assert run["identity"]["horizon_factor"] == 1.5
    assert run["requests"][0]["argv"][:2] == ["--policy", "passive"]


def test_horizon_factor_option_changes_t_max(tmp_path):
    states = tmp_path / "hand.csv"
    _hand_states(states)
    out = tmp_path / "run"
    argv = ["--policy", "passive", "--scenario", "iso", "--states", str(states), "--out", str(out),
            "--no-baseline"]  # fmt: skip
    assert eval_cli.main(argv + ["--horizon-factor", "1.0", "--no-progress"]) == 0
    # T_max = ceil(1.0 * 38.5) = 39 for K = 1 (SPEC.md: 39)
    assert [r["T_del"] for r in _read_csv(out / "results.csv")] == ["2", "39"]


def _lines(path):
    return sorted(path.read_text().splitlines()[1:])


def test_resume_after_interruption(tmp_path, monkeypatch, capsys):
    # 1,200 states of K = 2 in chunks of 500: chunks start at 0, 500 and 1000
    argv = ["--policy", "random", "--scenario", "iso", "--agents", "2", "--n-states", "1200",
            "--workers", "1", "--no-progress", "--no-baseline"]  # fmt: skip
    reference = tmp_path / "uninterrupted"
    assert eval_cli.main(argv + ["--out", str(reference)]) == 0

    real_play = runner.play_chunk
    played = []

    def interrupted_after_one(chunk):
        if played:
            raise KeyboardInterrupt
        played.append(int(chunk.idx[0]))
        return real_play(chunk)

    out = tmp_path / "cut"
    monkeypatch.setattr(runner, "play_chunk", interrupted_after_one)
    assert eval_cli.main(argv + ["--out", str(out)]) == 130
    assert "Run the same command again" in capsys.readouterr().err
    assert len(_lines(out / "results.csv")) == 500
    # simulate a line cut in half while it was being written
    with open(out / "results.csv", "a") as fh:
        fh.write("500,2,iso,random,3.1")

    def counting(chunk):
        played.append(int(chunk.idx[0]))
        return real_play(chunk)

    played.clear()
    monkeypatch.setattr(runner, "play_chunk", counting)
    assert eval_cli.main(argv + ["--out", str(out)]) == 0
    assert played == [500, 1000]  # the finished chunk is not played again
    assert _lines(out / "results.csv") == _lines(reference / "results.csv")
    assert (out / "summary.csv").read_text() == (reference / "summary.csv").read_text()
    # a third run finds everything done
    played.clear()
    assert eval_cli.main(argv + ["--out", str(out)]) == 0
    assert played == []
    assert "played 0 episodes" in capsys.readouterr().out


def test_process_pool_gives_the_same_results(tmp_path):
    base = ["--policy", "random", "passive", "--scenario", "dir-jam", "--agents", "1",
            "--n-states", "1100", "--no-progress", "--no-baseline"]  # fmt: skip
    one, two = tmp_path / "one", tmp_path / "two"
    assert eval_cli.main(base + ["--workers", "1", "--out", str(one)]) == 0
    assert eval_cli.main(base + ["--workers", "2", "--out", str(two)]) == 0
    assert _lines(one / "results.csv") == _lines(two / "results.csv")
    assert len(_lines(two / "results.csv")) == 2200


def test_summary_covers_only_the_requested_states(tmp_path):
    out = tmp_path / "run"
    base = ["--policy", "passive", "--scenario", "iso", "--agents", "1", "--out", str(out),
            "--no-progress", "--no-baseline"]  # fmt: skip
    assert eval_cli.main(base + ["--n-states", "300"]) == 0
    assert eval_cli.main(base + ["--n-states", "40"]) == 0
    assert len(_lines(out / "results.csv")) == 300
    summary = _read_csv(out / "summary.csv")
    assert summary[0]["n"] == "40"
    # passive with K = 1: a success needs the drone within 1 of both bases (T_del = 2)
    rows = [r for r in _read_csv(out / "results.csv") if int(r["idx"]) < 40]
    rate = np.mean([r["success"] == "1" for r in rows])
    assert float(summary[0]["success_rate"]) == pytest.approx(rate)
    assert all(r["T_del"] in ("2", "58") for r in rows)


def test_reference_format_file_takes_k_from_the_file(tmp_path):
    K = 2
    header = (
        "idx,R,Rcom,Ra,p_tx_x,p_tx_y,p_rx_x,p_rx_y,jammer_x,jammer_y,jammer_dx,jammer_dy,"
        "agent1_x,agent1_y,agent1_phi,agent2_x,agent2_y,agent2_phi,sigma,beta,seed,K"
    )
    # idx 7: R = 3, drones at (1, 0) and (2, 0): s -> 1 at step 1, 1 -> 2 at step 2, 2 -> r at
    # step 3 (each hop exactly R_com): delivered at T = 3 without moving.
    line = "7,3.0,1.0,1.8,0,0,3.0,0,1.5,50,0,0,1,0,0,2,0,0,0.1,0.99,1,2"
    path = tmp_path / "ref.csv"
    path.write_text(header + "\n" + line + "\n")
    out = tmp_path / "run"
    argv = ["--policy", "passive", "--scenario", "iso", "--states", str(path), "--out", str(out)]
    assert eval_cli.main(argv + ["--no-progress", "--no-baseline"]) == 0
    (row,) = _read_csv(out / "results.csv")
    assert (row["idx"], row["K"], row["success"], row["T_del"]) == ("7", str(K), "1", "3")
    # budget(3; 2) from SPEC.md's table, V = 0.99^3 budget
    budget = 0.008563631604393761 * 9 + 0.2630189822526008 * 3 + 0.5842598858548388
    assert float(row["V"]) == pytest.approx(0.99**3 * budget, rel=1e-12)


def test_refuses_a_folder_of_another_configuration(tmp_path, capsys):
    out = tmp_path / "run"
    base = ["--policy", "passive", "--scenario", "iso", "--agents", "1", "--n-states", "20",
            "--out", str(out), "--no-progress", "--no-baseline"]  # fmt: skip
    assert eval_cli.main(base) == 0
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(base + ["--horizon-factor", "1.0"])
    assert exc.value.code == 2
    assert "another configuration" in capsys.readouterr().err
    # the folder is untouched
    assert len(_lines(out / "results.csv")) == 20


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--states", "x.csv", "--agents", "3"], "do not give --agents"),
        (["--agents", "0"], "every K must be"),
        (["--n-states", "0"], "--n-states"),
        (["--workers", "-1"], "--workers"),
        (["--policy", "nobody"], "allowed: baseline, planner, passive, random, an SB3 model file"),
        (["--policy", "models/none.zip"], "does not exist"),
        (["--policy", "bad-name:x"], "has the form module:callable"),
        (["--bootstrap", "0"], "--bootstrap"),
        (["--scenario", "space"], "invalid choice"),
        (["--agents", "21"], "budget"),
    ],
)
def test_bad_arguments(tmp_path, capsys, extra, match):
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(["--out", str(tmp_path / "o"), "--no-progress", *extra])
    assert exc.value.code == 2
    assert match in capsys.readouterr().err


def test_bad_state_file_is_a_clear_error(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(["--states", str(path), "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    assert "unknown header" in capsys.readouterr().err


def test_help_documents_every_option(capsys):
    parser = eval_cli.build_parser()
    for action in parser._actions:
        assert action.help, action.option_strings
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(["--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for option in ("--policy", "--scenario", "--agents", "--n-states", "--states", "--out",
                   "--seed", "--horizon-factor", "--budget", "--workers", "--stochastic",
                   "--fallback", "--no-baseline", "--bootstrap", "--bootstrap-seed",
                   "relay-eval plot"):  # fmt: skip
        assert option in text


def test_no_arguments_means_baseline_on_1000_states_of_k3_in_every_scenario():
    args = eval_cli.build_parser().parse_args([])
    args.argv = []
    jobs, identity, _ = eval_cli.plan(args)
    assert {j.policy for j in jobs} == {"baseline"}
    assert [j.scenario for j in jobs] == ["iso", "iso-jam", "dir", "dir-jam"]
    assert {(j.config.n_agents, len(j.idx)) for j in jobs} == {(3, 1000)}
    assert identity["states"] == {"source": "evaluation sequence", "seed": 20250101}


def _baseline_available() -> bool:
    try:
        from relay_gym.baseline import BaselinePolicy  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.skipif(not _baseline_available(), reason="relay_gym.baseline not written yet")
def test_baseline_through_the_cli_delivers_everywhere(tmp_path):
    # SPEC.md: the baseline delivers in every state within T_max
    out = tmp_path / "run"
    argv = ["--policy", "baseline", "--agents", "1", "4", "--n-states", "60", "--out", str(out),
            "--no-progress"]  # fmt: skip
    assert eval_cli.main(argv) == 0
    rows = _read_csv(out / "results.csv")
    assert len(rows) == 2 * 4 * 60
    assert all(r["success"] == "1" for r in rows)
    summary = _read_csv(out / "summary.csv")
    assert len(summary) == 8 and all(float(s["success_rate"]) == 1.0 for s in summary)


def test_a_policy_that_cannot_be_made_fails_before_the_folder_is_written(tmp_path, capsys):
    from relay_gym.evaluation import policies

    def broken(config, seed):
        raise ValueError("policy 'broken': its package is missing")

    policies.register_policy("broken", broken, "for this test")
    try:
        with pytest.raises(SystemExit) as exc:
            eval_cli.main(["--policy", "broken", "--out", str(tmp_path / "o"), "--no-progress"])
    finally:
        del policies._REGISTRY["broken"]
    assert exc.value.code == 2
    assert "its package is missing" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_console_script_runs(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    script = Path(sys.executable).parent / "relay-eval"
    if not script.exists():
        pytest.skip("the relay-eval console script is not installed in this environment")
    out = tmp_path / "run"
    argv = [str(script), "--policy", "passive", "--scenario", "iso", "--agents", "2",
            "--n-states", "3", "--out", str(out), "--no-progress", "--no-baseline"]  # fmt: skip
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert len(_lines(out / "results.csv")) == 3
    assert "relay-eval: played 3 episodes" in done.stdout


def test_results_file_refusals(tmp_path):
    from relay_gym.evaluation.results import ResultsFile, format_rows

    metrics = {k: np.zeros(1) for k in ("success", "T_del", "D_tot", "V", "budget")}
    with pytest.raises(ValueError, match="must not contain commas"):
        format_rows("iso", 1, "models/a,b.zip", np.array([0]), np.array([2.0]), metrics)
    other = tmp_path / "other.csv"
    other.write_text("idx,R\n1,2\n")
    with pytest.raises(ValueError, match="not a relay-eval results file"):
        ResultsFile(other)
    broken = tmp_path / "broken.csv"
    broken.write_text("idx,K,scenario,policy,R,success,T_del,D_tot,V,budget\n0,1,iso\n")
    with pytest.raises(ValueError, match="line 2: 3 fields"):
        ResultsFile(broken)


def test_k_beyond_the_budget_table_with_the_derived_budget(tmp_path, capsys):
    # the budget table covers K <= 20 (SPEC.md); with --budget derived K = 21 is played, and its
    # states are the evaluation sequence of K = 21 (what the states of K alone depend on)
    from relay_gym.core.config import RelayConfig
    from relay_gym.evaluation.states import evaluation_states

    def argv(budget: str, out) -> list[str]:  # noqa: ANN001 - a Path
        return ["--policy", "passive", "--no-baseline", "--scenario", "iso", "--agents", "21",
                "--n-states", "2", "--budget", budget, "--out", str(out),
                "--no-progress"]  # fmt: skip

    assert eval_cli.main(argv("derived", tmp_path / "k21")) == 0
    rows = list(csv.DictReader(open(tmp_path / "k21" / "results.csv")))
    assert [int(r["K"]) for r in rows] == [21, 21]
    _, states = evaluation_states(RelayConfig(n_agents=21, budget="derived"), 2)
    # passive: nobody moves, so the sender's distance to the receiver is the state's R
    np.testing.assert_allclose([float(r["R"]) for r in rows], states.R, rtol=1e-9)
    with pytest.raises(SystemExit):
        eval_cli.main(argv("table", tmp_path / "t"))
    assert "use budget='derived'" in capsys.readouterr().err
