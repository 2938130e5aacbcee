"""MkDocs hook: pages that other parts of the project add are listed in the nav only when they
exist (the build stays strict for every other page)."""

from __future__ import annotations

from pathlib import Path

#: nav entries that may be absent from a checkout (their own work adds them)
OPTIONAL = {
    "training.md",
    "guarantees_train.md",
    "sweep.md",
    "cluster.md",
    "probes.md",
    "install.md",
    "scaling.md",
    "sweep_demo/report.md",
    "sweep_reduced_iso/report.md",
}


def _prune(nav: list, docs: Path) -> list:
    out = []
    for item in nav:
        if isinstance(item, dict):
            ((title, value),) = item.items()
            if isinstance(value, list):
                value = _prune(value, docs)
                if value:
                    out.append({title: value})
            elif not (value in OPTIONAL and not (docs / value).exists()):
                out.append(item)
        elif not (item in OPTIONAL and not (docs / item).exists()):
            out.append(item)
    return out


def on_config(config, **kwargs):  # noqa: ANN001, ANN201 - MkDocs' hook signature
    config["nav"] = _prune(config["nav"] or [], Path(config["docs_dir"]))
    return config
