"""``relay-eval plot learning-curve`` on run folders made by hand: the wall clock from
``time/elapsed_s`` (warm start included), the step-0 point of a warm start named in the legend,
every reference line explained."""

from __future__ import annotations

import json

import pytest
import yaml

from relay_gym.evaluation.learning_curves import (
    learning_curve_figure,
    plot_learning_curves,
    read_curves,
    warm_start_expert,
)

WARM_LABEL = "after the warm start (expert: planner)"
TARGET_LABEL = "0.9 x the baseline's V"


def _run(tmp_path, name, scalars, config=None, status=None):
    """A run folder whose TensorBoard log holds ``scalars``: (tag, value, step, wall time)."""
    from torch.utils.tensorboard import SummaryWriter

    run = tmp_path / name
    (run / "tb").mkdir(parents=True)
    writer = SummaryWriter(str(run / "tb"))
    for tag, value, step, wall in scalars:
        writer.add_scalar(tag, value, step, walltime=wall)
    writer.close()
    doc = {"tb_steps_per_game_step": 1, "settings": {"algo": "ppo", "view": "slot", "agents": 3}}
    doc.update(config or {})
    (run / "config.yaml").write_text(yaml.safe_dump(doc))
    if status is not None:
        (run / "status.json").write_text(json.dumps(status))
    return run


def _warm_run(tmp_path):
    """Started at wall time 1000 s; an 18 s warm start, its evaluation at step 0 (V 0.95 x the
    baseline's); one at 1,024 game steps (28.3 s in); paused, resumed and evaluated at 2,048
    game steps at wall time 5000 s, 60 s of training in all (the pause left out)."""
    record = {"expert": "planner", "n_states": 10, "epochs": 2, "step_0": None}
    scalars = [("time/elapsed_s", 0.0, 0, 1000.0)]
    for step, wall, v, ok, elapsed in ((0, 1018.0, 0.95, 1.0, 18.0),
                                       (1024, 1028.0, 0.97, 1.0, 28.3),
                                       (2048, 5000.0, 0.99, 1.0, 60.0)):  # fmt: skip
        scalars += [("eval/V_over_baseline", v, step, wall),
                    ("eval/success_rate", ok, step, wall),
                    ("time/elapsed_s", elapsed, step, wall + 0.1)]  # fmt: skip
    warm = {"expert": "planner", "n_states": 10, "epochs": 2}
    config = {"settings": {"algo": "ppo", "view": "slot", "agents": 3, "warm_start": warm}}
    return _run(tmp_path, "warm", scalars, config=config, status={"warm_start": record})


def _labels(ax):
    return ax.get_legend_handles_labels()[1]


def test_wall_clock_from_elapsed_includes_the_warm_start(tmp_path) -> None:
    curve = read_curves(_warm_run(tmp_path))["eval/V_over_baseline"]
    assert curve.steps.tolist() == [0, 1024, 2048]
    assert curve.minutes == pytest.approx([18.0 / 60, 28.3 / 60, 1.0], abs=1e-6)


def test_older_runs_keep_minutes_since_the_first_event(tmp_path) -> None:
    scalars = [("eval/success_rate", 0.5, 1000, 1030.0), ("train/loss", 1.0, 0, 1000.0),
               ("eval/success_rate", 0.8, 2000, 1120.0)]  # fmt: skip
    curve = read_curves(_run(tmp_path, "old", scalars))["eval/success_rate"]
    assert curve.minutes == pytest.approx([0.5, 2.0], abs=1e-6)


def test_warm_start_expert_from_any_record(tmp_path) -> None:
    assert warm_start_expert(_warm_run(tmp_path)) == "planner"
    only_settings = _run(tmp_path, "s", [("eval/success_rate", 1.0, 0, 1.0)],
                         config={"settings": {"warm_start": {"expert": "baseline"}}})  # fmt: skip
    assert warm_start_expert(only_settings) == "baseline"
    scratch = _run(tmp_path, "scratch", [("eval/success_rate", 1.0, 0, 1.0)],
                   config={"warm_start": None}, status={"warm_start": None})  # fmt: skip
    assert warm_start_expert(scratch) is None


def test_legend_names_the_warm_start_point_and_the_target_line(tmp_path) -> None:
    fig = learning_curve_figure([_warm_run(tmp_path)])
    v_steps, v_minutes, ok_steps, ok_minutes = fig.axes[:4]
    for ax in (v_steps, v_minutes):
        assert _labels(ax) == ["warm", WARM_LABEL, TARGET_LABEL]
        target = [ln for ln in ax.get_lines() if ln.get_label() == TARGET_LABEL][0]
        assert target.get_ydata()[0] == pytest.approx(0.9)
    for ax in (ok_steps, ok_minutes):
        assert _labels(ax) == ["warm", WARM_LABEL]
    point = [ln for ln in v_minutes.get_lines() if ln.get_label() == WARM_LABEL][0]
    assert point.get_xdata()[0] == pytest.approx(18.0 / 60)
    assert point.get_ydata()[0] == pytest.approx(0.95)
    assert point.get_marker() != [ln for ln in v_minutes.get_lines()][0].get_marker()


def test_from_scratch_run_has_no_warm_start_entry(tmp_path) -> None:
    scalars = [("eval/V_over_baseline", 0.2, 0, 10.0), ("eval/V_over_baseline", 0.6, 512, 20.0)]
    scratch = _run(tmp_path, "scratch", scalars, config={"warm_start": None})
    fig = learning_curve_figure([scratch, _warm_run(tmp_path)], labels=["a", "b"])
    assert _labels(fig.axes[0]) == ["a", "b", f"b: {WARM_LABEL}", TARGET_LABEL]
    paths = plot_learning_curves([scratch], tmp_path / "fig" / "lc", target=None)
    assert [p.name for p in paths] == ["lc.png", "lc.pdf"]
    assert all(p.stat().st_size > 1000 for p in paths)
