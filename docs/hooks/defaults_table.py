"""MkDocs hook: relay-train's settings, algorithms and defaults tables, made at every build.

``<!-- settings-table -->`` becomes the settings reference made from ``RunSettings``' one
declaration (:func:`relay_gym.training.settings.settings_reference_markdown`) and
``<!-- algorithms-table -->`` the algorithm registry's table
(:func:`relay_gym.training.algorithms.algorithms_markdown`).

A page line ``<!-- defaults-table -->`` is replaced by one Markdown table row per entry of
``relay_gym/training/conf/defaults.yaml``: the algorithm, where the entry applies (``base``, or
a scenario and a K key), and the settings it sets as dotted keys, so the page cannot drift from
the file the loader reads.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

TABLE = Path(__file__).resolve().parents[2] / "relay_gym" / "training" / "conf" / "defaults.yaml"
_MARK = re.compile(r"^<!-- defaults-table -->$", re.MULTILINE)


def flatten(mapping: dict, prefix: str = "") -> list[str]:
    """``key=value`` for every leaf of ``mapping`` (dotted keys; lists and scalars as YAML)."""
    out = []
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            out += flatten(value, f"{name}.")
        else:
            text = yaml.safe_dump(value, default_flow_style=True, width=1000).strip()
            out.append(f"{name}={text.removesuffix('...').strip()}")
    return out


def rows(table: dict) -> list[tuple[str, str, str]]:
    """(algorithm, where, settings) per entry: ``base`` first, then each scenario and K key."""
    out = []
    for algo, entries in table.items():
        for where, entry in (entries or {}).items():
            if where == "scenarios":
                for scenario, per_k in (entry or {}).items():
                    for k_key, settings in (per_k or {}).items():
                        out.append((algo, f"{scenario}, K {k_key}", settings or {}))
            else:
                out.append((algo, str(where), entry or {}))
    return [(a, w, "<br>".join(f"`{x}`" for x in flatten(s)) or "-") for a, w, s in out]


def defaults_markdown(path: Path = TABLE) -> str:
    table = yaml.safe_load(path.read_text())
    lines = ["| algorithm | applies to | settings |", "|---|---|---|"]
    lines += [f"| {a} | {w} | {s} |" for a, w, s in rows(table)]
    return "\n".join(lines)


_SETTINGS = re.compile(r"^<!-- settings-table -->$", re.MULTILINE)
_ALGORITHMS = re.compile(r"^<!-- algorithms-table -->$", re.MULTILINE)


def on_page_markdown(markdown: str, **kwargs: object) -> str:
    if _SETTINGS.search(markdown) or _ALGORITHMS.search(markdown):
        from relay_gym.training.algorithms import algorithms_markdown
        from relay_gym.training.settings import settings_reference_markdown

        markdown = _SETTINGS.sub(lambda m: settings_reference_markdown(), markdown)
        markdown = _ALGORITHMS.sub(lambda m: algorithms_markdown(), markdown)
    return _MARK.sub(lambda m: defaults_markdown(), markdown)
