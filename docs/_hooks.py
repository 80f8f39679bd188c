"""mkdocs hook (run by ``mkdocs build``; not part of the package): the API reference page
lists exactly the public names of :mod:`pegvib_opt` — read from the package's lazy import
table with :mod:`ast`, so the page can never miss or invent a name."""

from __future__ import annotations

import ast
from pathlib import Path

_INIT = Path(__file__).resolve().parent.parent / "pegvib_opt" / "__init__.py"
MARKER = "<!-- public-api -->"

#: Section title of each module prefix, in page order.
SECTIONS = [
    ("errors", "Errors"),
    ("schemas", "Study files"),
    ("geometry", "Chapter 3 — geometry"),
    ("search.vibration", "Chapter 3 — vibration parameters"),
    ("paths.trajectories", "Chapter 3 — sweep paths"),
    ("search.sweep", "Chapter 3 — the paper's sweep-time criterion"),
    ("search.coverage", "Chapter 3 — exact coverage and engagement times"),
    ("search", "Chapter 3 — frequency-ratio search"),
    ("paths", "Search strategies — path families and robot limits"),
    ("strategies", "Search strategies — objectives"),
    ("impact", "Chapter 2 — impact model"),
    ("engagement", "Chapter 4 — simulated bench and force strategy"),
    ("codesign", "Co-design"),
]


def public_table(init: Path = _INIT) -> dict[str, list[str]]:
    """``{module: [names]}`` of the lazy table in ``pegvib_opt/__init__.py``, names in the
    order of ``__all__``."""
    tree = ast.parse(init.read_text(encoding="utf-8"))
    table: dict[str, list[str]] = {}
    order: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "submod_attrs":
            table = ast.literal_eval(node.value)
        if (isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                                 for t in node.targets)):
            order = ast.literal_eval(node.value)
    rank = {n: i for i, n in enumerate(order)}
    return {m: sorted(ns, key=lambda n: rank.get(n, len(rank))) for m, ns in table.items()}


def _section(module: str) -> str:
    for prefix, title in SECTIONS:
        if module == prefix or module.startswith(prefix + "."):
            return title
    return "Other"


def api_markdown(table: dict[str, list[str]]) -> str:
    by_section: dict[str, list[tuple[str, str]]] = {}
    for module, names in table.items():
        for n in names:
            by_section.setdefault(_section(module), []).append((module, n))
    out = []
    for title in [t for _, t in SECTIONS] + ["Other"]:
        if title not in by_section:
            continue
        out.append(f"## {title}\n")
        for module, n in by_section[title]:
            out.append(f"::: pegvib_opt.{module}.{n}\n")
    return "\n".join(out)


def on_page_markdown(markdown, page, config, files):  # noqa: ARG001 (mkdocs hook signature)
    if MARKER in markdown:
        return markdown.replace(MARKER, api_markdown(public_table()))
    return markdown
