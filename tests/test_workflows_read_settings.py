"""The workflows read a study file only through its settings object (issue 18).

What a study file means lives in ``pegvib_opt/schemas/<study>.py``: its frozen settings
object names every value (units in the names) and does every conversion. A workflow
that indexes the configuration dict itself (``s.cfg["ratio"]``, ``cfg.get("run")``,
``raw[...]``) or a section taken out of it (``pc = s.cfg["paths"]; pc["k"]``) reads
the file around the schema, so this test walks the source of every ``pegvib_opt/workflows/*.py`` and fails
on any such subscript or ``.get``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

WORKFLOWS = sorted((Path(__file__).resolve().parents[1] / "pegvib_opt" / "workflows").glob("*.py"))
#: the names a configuration dict goes by in the workflows (and their settings attribute)
CONFIG_NAMES = {"cfg", "cfg0", "raw", "config", "merged"}


def _is_config(node: ast.AST, aliases: set[str]) -> bool:
    """``cfg``, ``s.cfg``, ``ctx.raw`` ..., a name bound to one or to a section of one,
    or a subscript of any of these (``cfg["a"]["b"]``)."""
    while isinstance(node, ast.Subscript):
        node = node.value
    if isinstance(node, ast.Name):
        return node.id in CONFIG_NAMES or node.id in aliases
    return isinstance(node, ast.Attribute) and node.attr in CONFIG_NAMES


def _aliases(tree: ast.AST) -> set[str]:
    """Names bound to a section of a configuration (``pc = s.cfg["paths"]``, also in a
    tuple assignment), to a fixed point."""
    aliases: set[str] = set()
    while True:
        before = len(aliases)
        for node in ast.walk(tree):
            if not isinstance(node, ast.Assign):
                continue
            for target in node.targets:
                pairs = [(target, node.value)]
                if isinstance(target, ast.Tuple) and isinstance(node.value, ast.Tuple):
                    pairs = list(zip(target.elts, node.value.elts, strict=False))
                for t, v in pairs:
                    if (isinstance(t, ast.Name) and isinstance(v, ast.Subscript)
                            and _is_config(v, aliases)):
                        aliases.add(t.id)
        if len(aliases) == before:
            return aliases


def config_reads(source: str, filename: str = "<source>") -> list[str]:
    """Every place ``source`` indexes a configuration dict or a section of one."""
    tree = ast.parse(source, filename)
    aliases = _aliases(tree)
    found = []
    for node in ast.walk(tree):
        where = f"{filename}:{getattr(node, 'lineno', '?')}"
        if isinstance(node, ast.Subscript) and _is_config(node.value, aliases):
            found.append(f"{where}: {ast.unparse(node)}")
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr == "get" and _is_config(node.func.value, aliases)):
            found.append(f"{where}: {ast.unparse(node)}")
    return found


def test_the_check_finds_what_it_forbids():
    src = ('def f(s, cfg, merged):\n'
           '    a = s.cfg["ratio"]["k"]\n'
           '    b = cfg.get("run")\n'
           '    c = merged["bench"]["enabled"]\n'
           '    pc, n = ctx.cfg["paths"], 3\n'
           '    e = pc.get("k")\n'
           '    return s.ratio_k, s.cfg, {"optuna": 1}, res["optuna"], n\n')
    got = config_reads(src)
    assert [g.split(":", 2)[1] for g in got].count("2") == 2  # s.cfg["ratio"]["k"] and its inner part
    assert any("cfg.get('run')" in g for g in got)
    assert any("merged['bench']['enabled']" in g for g in got)
    assert any("pc.get('k')" in g for g in got)  # through a name bound to a section
    assert not any("ratio_k" in g or "res[" in g for g in got)


@pytest.mark.parametrize("path", WORKFLOWS, ids=lambda p: p.name)
def test_workflow_reads_the_study_file_only_through_its_settings(path: Path):
    found = config_reads(path.read_text(encoding="utf-8"), path.name)
    assert not found, ("the workflow indexes the study file's dict; add a named, "
                       "unit-suffixed attribute to the settings object in "
                       "pegvib_opt/schemas/ and read that:\n  " + "\n  ".join(found))
