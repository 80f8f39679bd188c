"""Every code block of README.md, docs/*.md and examples/README.md runs (issue 24).

How a block is run (the same for every page, so a new block is tested without being
listed anywhere):
* ```python blocks: the blocks of one page, in order, as one script in a fresh
  interpreter, in an empty folder (later blocks may use earlier blocks' names).
* ```bash blocks: each command line, in order, in one empty folder per page that holds a
  copy of ``examples/`` (so ``examples/waypoints.csv`` works as written), through
  ``bash -c`` with this interpreter's ``bin`` first on ``PATH`` (so ``pegvib-opt`` is
  this checkout's) and exit status 0 required. Two kinds of lines are not run here, each
  for a stated reason, and everything else is: ``make …`` (the repository's own targets:
  ``.ci/run`` runs ``make test`` itself, and a study target is the ``pegvib-opt study-…``
  command that the study pages run) and ``pip install …`` (installing from a built wheel
  into a fresh environment is ``tests/test_wheel_install.py``).
* ```text blocks (and unlabelled ones) are shown, not run: file trees, and commands that
  need a host of the reader's (a database server named ``dbhost``); the page says where
  the same thing is tested.
A page whose blocks run a study is marked slow (minutes of work on two cores); the others
are in the fast suite.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), ROOT / "examples" / "README.md"]
_FENCE = re.compile(r"^(?P<indent> *)```(?P<info>[^\n`]*)\n(?P<body>.*?)^(?P=indent)```",
                    re.M | re.S)
_NOT_RUN = (("make ", "a make target (see the module docstring)"),
            ("pip install", "installing is tests/test_wheel_install.py"))
_STUDY = re.compile(r"\b(study-[a-z-]+|optimise-placement|run_study)\b")


def blocks(page: Path) -> list[tuple[str, str]]:
    """``(language, code)`` of every fenced block of ``page``, in order."""
    text = page.read_text(encoding="utf-8")
    out = []
    for m in _FENCE.finditer(text):
        indent = len(m.group("indent"))
        body = "\n".join(line[indent:] for line in m.group("body").splitlines())
        out.append((m.group("info").strip().split(" ")[0].lower() or "text", body))
    return out


def bash_commands(code: str) -> list[tuple[str, str | None]]:
    """``(command, reason it is not run or None)`` for each command line of a bash block
    (comments and blank lines dropped; a trailing comment stays, bash ignores it)."""
    out = []
    for line in code.splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        reason = next((why for start, why in _NOT_RUN if s.startswith(start)), None)
        out.append((s, reason))
    return out


def _page_id(page: Path) -> str:
    return str(page.relative_to(ROOT))


def _cases():
    for page in PAGES:
        if not page.is_file():
            continue
        bs = blocks(page)
        runnable = [b for b in bs if b[0] in ("python", "bash")]
        if not runnable:
            continue
        slow = any(_STUDY.search(code) for _, code in runnable)
        yield pytest.param(page, marks=[pytest.mark.slow] if slow else [], id=_page_id(page))


def _env() -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
           "MPLBACKEND": "Agg"}
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    return env


def test_every_page_is_found_and_every_block_has_a_known_kind():
    assert ROOT / "README.md" in PAGES and len(PAGES) >= 8
    kinds = {lang for page in PAGES if page.is_file() for lang, _ in blocks(page)}
    assert kinds <= {"python", "bash", "text", "toml"}, kinds


def test_the_block_parser_reads_indented_fences_and_skips_only_what_it_says():
    sample = ROOT / "README.md"
    langs = [lang for lang, _ in blocks(sample)]
    assert "bash" in langs and "python" in langs and "text" in langs
    cmds = bash_commands("make test  # x\n# comment\n\npegvib-opt impact --json\npip install .\n")
    assert cmds == [("make test  # x", _NOT_RUN[0][1]), ("pegvib-opt impact --json", None),
                    ("pip install .", _NOT_RUN[1][1])]


@pytest.mark.parametrize("page", list(_cases()))
def test_code_blocks_run(page, tmp_path):
    env = _env()
    shutil.copytree(ROOT / "examples", tmp_path / "examples",
                    ignore=shutil.ignore_patterns("*.ipynb", ".*"))
    ran = 0
    python = [code for lang, code in blocks(page) if lang == "python"]
    if python:
        script = tmp_path / "blocks.py"
        script.write_text("\n\n".join(python), encoding="utf-8")
        r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, f"{_page_id(page)} python blocks:\n{r.stderr[-3000:]}"
        ran += 1
    for lang, code in blocks(page):
        if lang != "bash":
            continue
        for cmd, reason in bash_commands(code):
            if reason is not None:
                continue
            r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, env=env,
                               capture_output=True, text=True, timeout=900)
            assert r.returncode == 0, (f"{_page_id(page)}: `{cmd}` exited {r.returncode}:\n"
                                       f"{(r.stderr or r.stdout)[-3000:]}")
            ran += 1
    assert ran > 0
