"""MkDocs hook: a table of the package's modules, one line each from the module's docstring.

A page line ``<!-- modules: relay_gym/core -->`` becomes a table of the modules of that folder
(read with ``ast``, nothing is imported), so the layout pages cannot go stale.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
_MARK = re.compile(r"^<!-- modules: (?P<folder>[\w/]+) -->$", re.MULTILINE)


def first_sentence(path: Path) -> str:
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    text = " ".join(doc.split("\n\n")[0].split())
    return text.replace("|", "\\|")


def module_table(folder: str) -> str:
    root = REPO / folder
    if not root.is_dir():
        raise ValueError(f"modules: {folder!r} is not a folder of the repository")
    rows = ["| module | what it is |", "|---|---|"]
    for path in sorted(root.glob("*.py")):
        name = ".".join(path.relative_to(REPO).with_suffix("").parts)
        if name.endswith(".__init__"):
            name = name[: -len(".__init__")]
        rows.append(f"| `{name}` | {first_sentence(path)} |")
    return "\n".join(rows)


def on_page_markdown(markdown: str, **kwargs: object) -> str:
    return _MARK.sub(lambda m: module_table(m.group("folder")), markdown)
