"""The package's import graph (imports inside functions included) has no cycle, and the game
core reaches none of the adapters, the baseline, the harness or the training code (issue 8)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "relay_gym"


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
