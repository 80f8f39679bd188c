"""The example notebooks (examples/*.ipynb) run top to bottom on their reduced
configurations (nbclient, a fresh kernel, in a temporary folder), and the shipped
waypoints file is a path `pegvib-opt search-time` accepts."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NOTEBOOKS = sorted(p.name for p in EXAMPLES.glob("*.ipynb"))


def test_one_notebook_per_chapter_committed_without_outputs():
    import nbformat

    assert {"chapter2_impact.ipynb", "chapter3_frequency_ratio.ipynb",
            "chapter4_engagement.ipynb"} <= set(NOTEBOOKS)
    for name in NOTEBOOKS:
        nb = nbformat.read(EXAMPLES / name, as_version=4)
        nbformat.validate(nb)
        code = [c for c in nb.cells if c.cell_type == "code"]
        assert code and all(not c.outputs and c.execution_count is None for c in code), name
        assert any("run_study" in c.source for c in code), name  # the public entry point


# chapters 2 and 4 draw every figure of their study (about 10 s of CPU each even
# reduced): slow; chapter 3 runs in the fast suite
SLOW = {"chapter2_impact.ipynb", "chapter4_engagement.ipynb"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n
                                  for n in NOTEBOOKS])
def test_notebook_runs(name, tmp_path):
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(EXAMPLES / name, as_version=4)
    env_path = os.environ.get("PYTHONPATH", "")
    os.environ["PYTHONPATH"] = str(ROOT) + (os.pathsep + env_path if env_path else "")
    try:
        NotebookClient(nb, timeout=600, kernel_name="python3",
                       resources={"metadata": {"path": str(tmp_path)}}).execute()
    finally:
        os.environ["PYTHONPATH"] = env_path
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors
    out = tmp_path / "example_results"
    folders = [p for p in out.iterdir() if p.is_dir()]
    assert folders and all((p / "manifest.json").is_file() for p in folders)


def test_shipped_waypoints_file_is_a_legal_search_path():
    """The README's command as written, from the checkout: the file is read, its 13
    waypoints all lie in U and the path engages from every start offset."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "search-time", "--path",
                        "waypoints", "--waypoints", "examples/waypoints.csv", "--json"],
                       capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert res["n_waypoints"] == 13 and res["name"] == "waypoints.csv"
    assert res["fraction_engaged"] == pytest.approx(1.0) and 0 < res["p95_s"] <= res["coverage_s"]
