"""The settings each cell's relay-train would resolve, worked out before anything runs.

:func:`resolve_grid_settings` loads every (algorithm entry, scenario, K) of a grid the way
relay-train loads a new run (:func:`relay_gym.training.loader.load_settings`: the defaults
table, ``hyperparams``, the options, the ``set`` overrides) and runs its framework's own checks
(:func:`relay_gym.training.frameworks.check_settings`), so an unknown ``set`` key or a bad value
is a :class:`~relay_gym.sweep.grid.GridError` at the grid check, not a failure of each cell at
train time. The seeds of a cell share its settings, so they are loaded once per
(entry, scenario, K). A framework that is not installed skips its own checks (the cell then
fails at train time with relay-train's message).

:func:`recipe` names how a cell's model starts: ``from scratch`` or ``warm start from EXPERT``
(:func:`relay_gym.models.envelope.recipe_label` of the resolved ``warm_start`` setting, however
it was given).

:func:`settings_drift` compares a cell that has trained with what the grid resolves now: a
finished or interrupted cell keeps the settings it was trained with (its config.yaml), so after
a change of the defaults table, a grid file or a ``--hyperparams`` file its results no longer
say what the grid says. The sweep names every such cell (its plan and a warning) and leaves it
as it is: nothing finished is thrown away, and moving its run folder aside trains it anew.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from relay_gym.models.envelope import FROM_SCRATCH, recipe_label
from relay_gym.sweep.cells import Cell
from relay_gym.sweep.grid import Algorithm, Grid, GridError

#: Settings that say how a run ran, not what it learned: a cell resumed on another machine or
#: with other ``--cpus-per-run`` is not a different cell. ``steps`` is the cell state's own
#: check (:func:`relay_gym.sweep.cell_state.inspect`: fewer is ``resume``, more ``broken``).
NOT_DRIFT = ("device", "threads", "steps")


def _train_args(a: Algorithm, scenario: str, K: int, seed: int) -> Any:
    from relay_gym.training.loader import TrainArgs

    return TrainArgs(algo=a.algo, scenario=scenario, agents=K, steps=a.steps_at(K), seed=seed,
                     view=a.view, critic=a.critic, action_type=a.action_type,
                     hyperparams=str(a.hyperparams) if a.hyperparams else None,
                     overrides=list(a.overrides),
                     defaults=a.defaults or "tuned", warm_start=a.warm_start)  # fmt: skip


def _entries(grid: Grid) -> Iterator[tuple[Algorithm, str, int]]:
    for a in grid.algorithms:
        for scenario in grid.scenarios_of(a):
            for K in grid.agents_of(a, scenario):
                yield a, scenario, K


def resolve_grid_settings(grid: Grid, framework_checks: bool = True) -> dict[tuple, Any]:
    """(name, scenario, K) -> the RunSettings relay-train would start the cells with;
    :class:`GridError` naming the entry and relay-train's message for any it would refuse.
    ``framework_checks`` False skips the frameworks' own checks (they import the frameworks)."""
    from relay_gym.training.loader import load_settings

    out: dict[tuple, Any] = {}
    for a, scenario, K in _entries(grid):
        where = f"algorithms[{a.name}] at {scenario} K={K}"
        try:
            settings, _ = load_settings(_train_args(a, scenario, K, grid.seeds[0]))
            if framework_checks:
                _framework_check(settings)
        except ValueError as exc:
            raise GridError(f"grid {str(grid.path)!r}: {where}: relay-train would refuse the "
                            f"cell: {exc}") from None  # fmt: skip
        out[(a.name, scenario, K)] = settings
    return out


def _framework_check(settings: Any) -> None:
    from relay_gym.training.frameworks import check_settings

    try:
        check_settings(settings)
    except ImportError:  # the framework is not installed here: relay-train says so at train time
        pass


def recipe(warm_start: Any) -> str:
    """``from scratch`` or ``warm start from EXPERT`` for a resolved ``warm_start`` setting (a
    :class:`~relay_gym.training.settings.WarmStartSettings`, its mapping as config.yaml records
    it, None, or an expert's name): :func:`relay_gym.models.envelope.recipe_label`."""
    return recipe_label(warm_start)


def labelled(name: str, recipe_text: str) -> str:
    """A cell's algorithm label with its recipe: ``mappo (warm start from planner)``; a model
    trained from scratch keeps its bare name."""
    return name if recipe_text == FROM_SCRATCH else f"{name} ({recipe_text})"


def settings_drift(cell: Cell, settings: Mapping[tuple, Any]) -> list[str]:
    """``KEY: TRAINED -> NOW`` for every setting (dotted key, :data:`NOT_DRIFT` aside) in which
    the cell's run folder (its config.yaml) differs from what the grid resolves for it now
    (``settings``: :func:`resolve_grid_settings`, whose seed is replaced by the cell's); empty
    when the cell has not started, its config.yaml cannot be read, or nothing differs."""
    import yaml

    from relay_gym.training.loader import settings_diff
    from relay_gym.training.settings import RunSettings

    now = settings.get((cell.name, cell.scenario, cell.agents))
    if now is None:
        return []
    try:
        saved = yaml.safe_load((cell.run_dir / "config.yaml").read_text())["settings"]
        trained = RunSettings.from_dict(saved)
    except (OSError, ValueError, TypeError, KeyError, yaml.YAMLError):
        return []
    return [f"{key}: {old!r} -> {new!r}"
            for key, old, new in settings_diff(trained, now.replace(seed=cell.seed))
            if key.split(".")[0] not in NOT_DRIFT]  # fmt: skip


def drift_note(drift: list[str]) -> str:
    """The words the sweep adds to a cell whose settings drifted (:func:`settings_drift`)."""
    keys = "; ".join(drift)
    return (f"trained with other settings than the grid resolves now ({keys}); kept as it "
            "is: move its run folder aside to train it with the current ones")  # fmt: skip
