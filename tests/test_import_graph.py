"""The package's import graph (imports inside functions included) has no cycle, the game core
reaches none of the adapters, the baseline, the harness or the training code (issue 8), no module
imports a higher layer of :data:`relay_gym.layers.LAYERS`, and docs/layout.md lists the same
layers in the same order (issue 29, item 5)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

from relay_gym.layers import LAYERS

PACKAGE = Path(__file__).resolve().parents[1] / "relay_gym"
LAYOUT_PAGE = PACKAGE.parent / "docs" / "layout.md"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _graph() -> dict[str, set[str]]:
    """module -> the relay_gym modules it imports anywhere in its source (function bodies too).

    ``from relay_gym.a import b`` counts as importing ``relay_gym.a.b`` when that is a module,
    else ``relay_gym.a``; the implicit import of parent packages is not an edge."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        edges: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [
                    f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules
                    else node.module
                    for a in node.names
                ]  # fmt: skip
            edges |= {t for t in targets if t in modules and t != name}
        graph[name] = edges
    return graph


def _reach(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for nxt in graph[todo.pop()]:
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def test_no_import_cycle() -> None:
    graph = _graph()
    cycles = sorted(m for m in graph if m in _reach(graph, m))
    assert cycles == [], f"modules on an import cycle: {cycles}"


def test_core_reaches_only_the_core() -> None:
    graph = _graph()
    for module in graph:
        if module.startswith("relay_gym.core."):
            outside = sorted(m for m in _reach(graph, module) if not m.startswith("relay_gym.core"))
            assert outside == [], f"{module} reaches {outside}"
    assert "relay_gym.core.engine" in graph  # the graph did find the package


def _layer(module: str) -> str | None:
    """The layer of a module (its subpackage), None for a top-level module."""
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS) else None


def _upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """'a -> b' for each import of a module b of a higher layer than a's, or of a top-level
    module, by a module a of a layer."""
    bad = []
    for module, targets in sorted(graph.items()):
        own = _layer(module)
        if own is None:
            continue
        for target in sorted(targets):
            other = _layer(target)
            if other is None or LAYERS.index(other) > LAYERS.index(own):
                bad.append(f"{module} -> {target}")
    return bad


def test_every_subpackage_has_a_layer() -> None:
    subpackages = sorted(p.parent.name for p in PACKAGE.glob("*/__init__.py"))
    assert subpackages == sorted(LAYERS)


def test_no_module_imports_a_higher_layer() -> None:
    assert _upward_imports(_graph()) == []


def test_the_layer_check_sees_an_upward_import_inside_a_function() -> None:
    # a harness module that imported the trainers inside a function, and one that imported the
    # top-level demo, would be reported; imports within a layer or downward are not
    graph = {"relay_gym.evaluation.a": {"relay_gym.training.b", "relay_gym.models.c"},
             "relay_gym.models.c": {"relay_gym.core.d", "relay_gym.demo"},
             "relay_gym.sweep.e": {"relay_gym.training.b"},
             "relay_gym.demo": {"relay_gym.sweep.e"}}  # fmt: skip
    assert _upward_imports(graph) == [
        "relay_gym.evaluation.a -> relay_gym.training.b",
        "relay_gym.models.c -> relay_gym.demo",
    ]


def test_the_layout_page_lists_the_layers_in_their_order() -> None:
    text = LAYOUT_PAGE.read_text()
    order = re.search(r"^Layers, lowest first: (.+)\.$", text, re.MULTILINE)
    assert order is not None, "docs/layout.md: no line 'Layers, lowest first: ...'"
    assert re.findall(r"`(\w+)`", order.group(1)) == list(LAYERS)
    sections = re.findall(r"^<!-- modules: relay_gym/(\w+) -->$", text, re.MULTILINE)
    assert sections == list(LAYERS)


def test_public_names_stay_where_users_find_them() -> None:
    import pydoc

    import relay_gym
    from relay_gym.baseline import BaselinePolicy

    names = ["RelayEnv", "RelayVectorEnv", "RelayConfig", "RelayEngine", "parallel_env",
             "slot_vec_env", "game_vec_env", "BaselinePolicy"]  # fmt: skip
    for name in names:
        obj = getattr(relay_gym, name)
        assert obj.__doc__ and name in pydoc.render_doc(obj)
    assert relay_gym.BaselinePolicy is BaselinePolicy
