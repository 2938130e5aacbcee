"""The package's layers, lowest first: a module imports only modules of its own layer or of a
lower one (``tests/test_import_graph.py`` checks every import, those inside functions too, and
that ``docs/layout.md`` lists the same order). The top-level modules (``relay_gym/__init__.py``,
``relay_gym/demo.py``) stand above every layer; no layer imports them.

Training may import the harness (evaluation is below it); the harness never imports training,
and nothing imports the sweep.
"""

from __future__ import annotations

#: The subpackages of ``relay_gym``, lowest layer first.
LAYERS: tuple[str, ...] = (
    "core",
    "baseline",
    "planner",
    "envs",
    "models",
    "evaluation",
    "training",
    "sweep",
)
