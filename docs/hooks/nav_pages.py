"""MkDocs hook: every nav entry must name a page that exists; the build fails on a missing one
(MkDocs itself only warns, and a missing page would drop out of the site without a word)."""

from __future__ import annotations

from pathlib import Path

from mkdocs.exceptions import PluginError


def missing_pages(nav: list, docs: Path) -> list[str]:
    """The nav's page paths (relative to ``docs``) that are not files; external links aside."""
    out = []
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        if isinstance(value, list):
            out += missing_pages(value, docs)
        elif "://" not in value and not (docs / value).is_file():
            out.append(value)
    return out


def on_config(config, **kwargs):  # noqa: ANN001, ANN201 - MkDocs' hook signature
    missing = missing_pages(config["nav"] or [], Path(config["docs_dir"]))
    if missing:
        raise PluginError(f"nav lists pages that do not exist: {', '.join(missing)}")
    return config
