"""relay-train --algo set-mappo is driven by relay-train's settings: held-out states from
``eval.n_states`` / ``eval.seed``, evaluations every ``eval.every`` and checkpoints every
``checkpoint_every`` game steps (not at the stage ends), both at the last step; the set
trainer's own ``hyperparams.eval_states`` is refused before the run folder is touched. The step
counts are worked out by hand from the settings below."""

from __future__ import annotations

import json

import pytest

from tests.helpers import replayed_set_v

pytest.importorskip("torch")
pytest.importorskip("tensorboard")

# 4 games x 4 steps = 16 game steps per iteration; stages of 48 (three iterations) cycling
# K = 1, 2: stage ends at 48, 96 and 144, then a last stage (K = 2) cut at 160 after 16 steps
HP = ["hyperparams.stage_agents=[1,2]", "hyperparams.stage_steps=48", "hyperparams.n_steps=4",
      "hyperparams.minibatches=2", "hyperparams.epochs=1", "hyperparams.hidden=8",
      "hyperparams.embed=8", "warm_start=null"]  # fmt: skip


def _argv(out, steps: int, *settings: str) -> list[str]:  # noqa: ANN001 - a Path
    return ["--algo", "set-mappo", "--scenario", "iso", "--agents", "2", "--steps", str(steps),
            "--seed", "0", "--out", str(out), "--set", "n_games=4", *HP, *settings]  # fmt: skip


def _eval_steps(run, tag: str = "eval/V_over_baseline") -> list[int]:  # noqa: ANN001 - a Path
    from relay_gym.evaluation.learning_curves import read_curves

    return [int(s) for s in read_curves(run, (tag,))[tag].steps]


def _checkpoint_steps(run) -> tuple[list[int], list[int]]:  # noqa: ANN001 - a Path
    state = sorted(int(p.name[11:23]) for p in (run / "checkpoints").glob("checkpoint_*.pt"))
    actor = sorted(int(p.name[5:17]) for p in (run / "checkpoints").glob("step_*.set.pt"))
    return state, actor


def test_evaluations_and_checkpoints_follow_relay_trains_cadences(tmp_path, relay_train):
    out = tmp_path / "run"
    settings = ["eval.every=56", "eval.n_states=3", "eval.seed=5", "checkpoint_every=64"]
    assert relay_train(*_argv(out, 160, *settings)) == 0
    # iterations end at 16, 32, ..., 160. Evaluation due at >= 56: 64 (next due at 112),
    # 112 (next at 168), and the last step 160; none at the stage ends 48, 96, 144
    assert _eval_steps(out) == [64, 112, 160]
    # every evaluation plays each trained K (K_1/eval/V_mean, K_2/eval/V_mean; eval/V_mean is
    # the mean over K)
    for tag in ("K_1/eval/V_mean", "K_2/eval/V_mean", "eval/V_mean"):
        assert _eval_steps(out, tag) == [64, 112, 160]
    # checkpoint due at >= 64: 64 (next at 128), 128 (next at 192), and the last step 160
    assert _checkpoint_steps(out) == ([64, 128, 160], [64, 128, 160])
    status = json.loads((out / "status.json").read_text())
    assert (status["state"], status["game_steps"], status["stage"]) == ("finished", 160, 3)
    assert status["frames_per_k"] == {"1": 96, "2": 64}  # 48 + 48 at K = 1, 48 + 16 at K = 2
    # the evaluations were on eval.n_states = 3 held-out states of eval.seed = 5 per K: the
    # best model re-played on exactly those states gives best_eval_V (its mean V over K = 1, 2)
    replayed = replayed_set_v(out / "best_model.set.pt", (1, 2), 3, 5)
    assert status["best_eval_V"] == pytest.approx(replayed, abs=1e-9)
    assert not (out / "set_config.yaml").exists()  # relay-train's config.yaml is the record


def test_no_evaluation_when_eval_n_states_is_0(tmp_path, relay_train):
    out = tmp_path / "run"
    assert relay_train(*_argv(out, 64, "eval.n_states=0", "checkpoint_every=32")) == 0
    assert _checkpoint_steps(out) == ([32, 64], [32, 64])
    with pytest.raises(ValueError, match="logged none"):
        _eval_steps(out)
    assert not (out / "best_model.set.pt").exists()
    assert (out / "final_model.set.pt").exists()
    assert json.loads((out / "status.json").read_text())["best_eval_V"] is None


@pytest.mark.parametrize(
    ("key", "instead"), [("eval_states", "eval.n_states"), ("heldout_seed", "eval.seed")]
)
def test_the_set_trainers_own_eval_keys_are_refused_before_the_folder(
    tmp_path, relay_train, capsys, key, instead
):
    out = tmp_path / "run"
    assert relay_train(*_argv(out, 64, f"hyperparams.{key}=4")) == 2
    err = capsys.readouterr().err
    assert f"hyperparams.{key}" in err and instead in err
    assert not out.exists()


def test_stage_grow_adds_one_k_every_grow_stages() -> None:
    from relay_gym.training.set_train import stage_agent

    # worked by hand: grow 2 over K = 1, 2, 3 -> K = 1 alone for stages 0, 1; then 1, 2 in turn
    # (stage 2: 2 % 2 = 0 -> 1; stage 3 -> 2); from stage 4 all three (4 % 3 = 1 -> 2, 5 -> 3,
    # 6 -> 1)
    assert [stage_agent([1, 2, 3], s, 2) for s in range(8)] == [1, 1, 1, 2, 2, 3, 1, 2]
    assert [stage_agent([1, 2, 3], s) for s in range(4)] == [1, 2, 3, 1]  # 0: every K in turn
    assert [stage_agent([5], s, 3) for s in range(3)] == [5, 5, 5]
