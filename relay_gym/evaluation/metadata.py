"""The ``.meta.json`` file beside a saved model: read and checked in one place for every model
format of the harness (SB3 ``.zip``, TorchRL ``.pt``)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


def read_meta_file(
    path: Path, fmt: str, version: int, required: tuple[str, ...], what: str, hint: str
) -> dict[str, Any]:
    """The JSON metadata at ``path``, checked to be format ``fmt`` version ``version`` with the
    ``required`` fields. ``ValueError`` names the file; a missing file names ``what`` (the model)
    and ``hint`` (how such models are saved)."""
    if not path.exists():
        raise ValueError(f"{what}: no metadata file {str(path)!r}; {hint}")
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{str(path)!r}: not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{str(path)!r}: not a JSON object")
    if meta.get("format") != fmt or meta.get("version") != version:
        raise ValueError(
            f"{str(path)!r}: format {meta.get('format')!r} version {meta.get('version')!r}; "
            f"expected {fmt!r} version {version}"
        )
    missing = [k for k in required if k not in meta]
    if missing:
        raise ValueError(f"{str(path)!r}: missing fields {missing}")
    return meta


def write_text_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through ``NAME.partial`` and a rename: readers see the old
    file or the new one, never a part (a full disk or a kill leaves the old one)."""
    tmp = path.with_name(path.name + ".partial")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
