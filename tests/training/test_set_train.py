"""relay-train --algo set-mappo: stages cycling K, one actor across them, the run folder, the
one TensorBoard writer (per-K tags), --resume across stages, and the hyperparameters' checks
(tiny runs; counts worked out from the settings)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("torch")
pytest.importorskip("tensorboard")

from relay_gym.models.set_model import load_set_policy  # noqa: E402

# 4 games x 4 steps = 16 game steps per iteration; 16 per stage: one iteration per stage
TINY = ["--set", "n_games=4", "hyperparams.stage_steps=16", "hyperparams.n_steps=4",
        "hyperparams.minibatches=2", "hyperparams.epochs=1", "hyperparams.hidden=8",
        "hyperparams.embed=8", "eval.n_states=4", "hyperparams.eval_agents=[4]",
        "eval.every=16", "checkpoint_every=16", "warm_start=null"]  # fmt: skip


def _run(relay_train, out, steps: int, *extra: str) -> int:  # noqa: ANN001
    argv = ["--algo", "set-mappo", "--agents", "1", "2", "--steps", str(steps), "--out", str(out)]
    return relay_train(*argv, *TINY, *extra)


def test_stages_cycle_k_and_resume_continues(tmp_path, relay_train) -> None:
    out = tmp_path / "run"
    assert _run(relay_train, out, 32) == 0  # stages 0 (K=1) and 1 (K=2)
    meta = json.loads((out / "final_model.set.meta.json").read_text())
    assert meta["n_agents_seen"] == [1, 2] and meta["frames_per_k"] == {"1": 16, "2": 16}
    assert meta["team_size_invariant"] is True and meta["extra"]["warm_start"] is None
    assert _run(relay_train, out, 64) == 2  # a used folder is refused without --resume
    # --resume to 64 game steps: stages 2 (K=1) and 3 (K=2) follow
    assert relay_train("--algo", "set-mappo", "--steps", "64", "--out", str(out), "--resume") == 0
    meta = json.loads((out / "final_model.set.meta.json").read_text())
    assert meta["frames_per_k"] == {"1": 32, "2": 32}
    assert meta["extra"]["game_steps"] == 64
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "finished" and status["stage"] == 4
    ckpts = sorted(p.name for p in (out / "checkpoints").glob("checkpoint_*.pt"))
    assert ckpts == [f"checkpoint_{n:012d}.pt" for n in (16, 32, 48, 64)]
    assert not (out / "set_config.yaml").exists()  # relay-train's config.yaml only
    assert (out / "best_model.set.pt").exists()
    # the one model plays a K it never saw
    from relay_gym.core.config import RelayConfig

    policy = load_set_policy(out, RelayConfig(n_agents=6))
    assert policy.meta["n_agents_seen"] == [1, 2]


def test_one_writer_with_per_k_tags_in_game_steps(tmp_path, relay_train, scalars) -> None:
    out = tmp_path / "run"
    assert _run(relay_train, out, 32) == 0
    assert [p.name for p in (out / "tb").iterdir() if p.is_dir()] == []  # one writer
    tags = scalars(out)
    # evaluations at 16 and 32 at the trained K = 1, 2 and at eval_agents' K = 4; the summary
    assert [s for s, _ in tags["K_1/eval/V_mean"]] == [16, 32]
    assert [s for s, _ in tags["K_4/eval/success_rate"]] == [16, 32]
    assert [s for s, _ in tags["eval/V_over_baseline"]] == [16, 32]
    assert [s for s, _ in tags["K_1/train/policy_loss"]] == [16]  # stage 0
    assert [s for s, _ in tags["K_2/train/policy_loss"]] == [32]  # stage 1
    assert [s for s, _ in tags["train/stage_K"]] == [16, 32]


@pytest.mark.parametrize(("setting", "message"), [
    ("hyperparams.nope=1", "unknown keys"),
    ("hyperparams.lr=fast", "hyperparams.lr: got 'fast'; allowed: a number"),
    ("hyperparams.n_steps=0", "hyperparams.n_steps: got 0"),
    ("hyperparams.best_min_success=1.5", "best_min_success: got 1.5"),
    ("hyperparams.stage_agents=[0]", "stage_agents: got [0]"),
    ("warm_start.expert=oracle", "warm_start.expert"),
])  # fmt: skip
def test_bad_hyperparameters_are_refused_before_the_folder(
    tmp_path, relay_train, capsys, setting, message
) -> None:
    out = tmp_path / "x"
    assert _run(relay_train, out, 32, setting) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_relay_train_and_relay_eval_through_the_registries(tmp_path, relay_train) -> None:
    from relay_gym.evaluation.cli import main as eval_main
    from relay_gym.evaluation.results import read_results

    run = tmp_path / "r"
    argv = ["--algo", "set-mappo", "--scenario", "iso", "--agents", "2", "--steps", "32"]
    assert relay_train(*argv, "--out", str(run), *TINY, "hyperparams.stage_agents=[2,1]") == 0
    meta = json.loads((run / "final_model.set.meta.json").read_text())
    assert meta["frames_per_k"] == {"1": 16, "2": 16}
    assert meta["extra"]["settings"]["hyperparams"]["stage_agents"] == [2, 1]
    out = tmp_path / "eval"
    argv = ["--policy", str(run), "--agents", "3", "6", "--scenario", "iso", "--n-states", "2",
            "--out", str(out), "--no-progress"]  # fmt: skip
    assert eval_main(argv) == 0
    res = read_results(out / "results.csv")
    mine = res["policy"] == str(run)
    assert sorted(set(res["K"][mine].tolist())) == [3, 6] and mine.sum() == 4
