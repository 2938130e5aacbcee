"""``relay-sweep --only KEY=VALUE``: the cells of the grid a sweep runs this time.

``KEY`` is one of :data:`ONLY_KEYS` (``name``: the algorithm entry's label, ``scenario``, ``K``,
``seed``) and ``VALUE`` one of the grid's values of it, or several separated by commas
(``--only K=1,3``). The option may be repeated: uses of one key add their values
(``--only K=1 --only K=3`` is ``--only K=1,3``), and a cell is selected when it has one of the
given values of every key given (``--only name=mappo --only K=5``: MAPPO's K = 5 cells). Cells
not selected are left as they are, and counted as not selected. A key or value the grid does not
have is a :class:`~relay_gym.sweep.grid.GridError` of one line listing the allowed ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from relay_gym.sweep.cells import Cell
from relay_gym.sweep.grid import Grid, GridError

#: The keys of ``--only``.
ONLY_KEYS = ("name", "scenario", "K", "seed")


@dataclass(frozen=True)
class Selection:
    """The values of each key given (a key not given selects every value)."""

    values: tuple[tuple[str, frozenset], ...]

    def __call__(self, cell: Cell) -> bool:
        """Whether ``cell`` is selected."""
        return all(_value(cell, key) in allowed for key, allowed in self.values)

    def describe(self) -> str:
        """The selection as ``--only`` options, for messages."""
        return " ".join(f"--only {key}={','.join(map(str, sorted(v, key=str)))}"
                        for key, v in self.values)  # fmt: skip


def _value(cell: Cell, key: str) -> str | int:
    return {"name": cell.name, "scenario": cell.scenario, "K": cell.agents, "seed": cell.seed}[key]


def _grid_values(grid: Grid, key: str) -> tuple:
    if key == "name":
        return tuple(a.name for a in grid.algorithms)
    if key == "seed":
        return grid.seeds
    of = grid.scenarios_of if key == "scenario" else grid.agents_of
    return tuple(dict.fromkeys(v for a in grid.algorithms for v in of(a)))


def parse_only(items: Sequence[str], grid: Grid) -> Selection | None:
    """The :class:`Selection` of the ``--only`` values ``items`` (None when none is given);
    :class:`GridError` for a malformed item, an unknown key or a value the grid lacks."""
    if not items:
        return None
    chosen: dict[str, set] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not text:
            raise GridError(f"--only {item!r}: expected KEY=VALUE[,VALUE...] with a key of "
                            f"{', '.join(ONLY_KEYS)}")  # fmt: skip
        if key not in ONLY_KEYS:
            raise GridError(f"--only {item!r}: unknown key {key!r}; allowed: "
                            f"{', '.join(ONLY_KEYS)}")  # fmt: skip
        allowed = _grid_values(grid, key)
        for raw in text.split(","):
            value: str | int = raw.strip()
            if key in ("K", "seed") and str(value).lstrip("-").isdigit():
                value = int(value)
            if value not in allowed:
                raise GridError(f"--only {item!r}: {key} {raw.strip()!r} is not in the grid "
                                f"{str(grid.path)!r}; allowed: "
                                f"{', '.join(map(str, allowed))}")  # fmt: skip
            chosen.setdefault(key, set()).add(value)
    return Selection(tuple((k, frozenset(chosen[k])) for k in ONLY_KEYS if k in chosen))
