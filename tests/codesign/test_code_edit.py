"""Identity of the co-design study (issue 20): after an edit of the co-design code in a
copy of the package, a rerun into the same folder recomputes every memoised step — the
IPOPT placements, the polish, the grid chunks and the NSGA-II study — and every table
that depends on the edit changes. (Before, three tables stayed byte-identical to the old
run, stamped with the new code version, because the memoised steps hashed only the
decorated function and the Optuna study name carried no code hash.)"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

CFG = {
    "parts": {"alpha_deg": [45.0, 50.0]},
    "optuna": {"n_trials": 8, "population_size": 4, "polish_trials": 2, "polish_restarts": 1,
               "polish_nm_evals": 2, "seed": 3, "n_sample": 4, "polish_k_scan": 2},
    "law": {"n_points": 1, "polish_nm_evals": 0},
    "placement": {"n_starts": 1},
    "grid": {"alpha_deg": [45.0, 50.0, 5.0], "chamfer_width_mm": [1.0, 4.0, 3.0],
             "k": [0.9, 1.3, 0.4], "theta_deg": [0.0, 90.0, 90.0], "n_xy": 5, "n_theta4": 2},
    "run": {"n_jobs": 1},
}

def _run(pkg: Path, out: Path) -> None:
    import tomli_w

    cfg = out.parent / "codesign.toml"
    cfg.write_text(tomli_w.dumps(CFG))
    env = dict(os.environ, PYTHONPATH=str(pkg))
    r = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "study-codesign", "--config",
                        str(cfg), "--out", str(out), "--no-progress"],
                       env=env, capture_output=True, text=True, timeout=600, cwd=pkg)
    assert r.returncode == 0, r.stderr[-3000:]


def _state(out: Path) -> tuple[dict[str, bytes], set[str], set[str]]:
    import optuna

    from pegvib_opt.runs.optuna_storage import make_storage

    tables = {p.name: p.read_bytes() for p in out.glob("*.csv")}
    cache = {p.name for p in (out / ".cache").rglob("*.npz")}
    studies = set(optuna.get_all_study_names(make_storage(str(out / "optuna.journal"))))
    return tables, cache, studies


@pytest.mark.slow
def test_an_edit_of_the_codesign_code_recomputes_every_step(tmp_path):
    pkg = tmp_path / "pkg"
    shutil.copytree(ROOT / "pegvib_opt", pkg / "pegvib_opt",
                    ignore=shutil.ignore_patterns("__pycache__"))
    out = tmp_path / "out"
    _run(pkg, out)
    tables0, cache0, studies0 = _state(out)
    assert cache0 and len(studies0) == 1
    # the edit: the largest feasible ω halved (kept >= the robot's minimum), which every
    # design with ω at its limit, the grid and the paper's design go through
    src = pkg / "pegvib_opt" / "codesign" / "problem.py"
    text = src.read_text()
    old = "    return OmegaLimits(lim.delay_rad_s, lim.chamfer_rad_s, lim.resonance_rad_s, hi, upper"
    assert text.count(old) == 1
    src.write_text(text.replace(old, "    upper = max(lo, upper / 2)  # edited\n" + old))
    _run(pkg, out)
    tables1, cache1, studies1 = _state(out)
    # every memoised step ran again: none of the old entries was enough, a new study
    assert len(cache1 - cache0) >= len(cache0), (len(cache0), len(cache1))
    assert len(studies1 - studies0) == 1
    # every table the edit reaches changed (placements depend on α only, not on ω)
    for name in ("trials.csv", "pareto_front.csv", "paper_design.csv", "grid_front.csv",
                 "knee_designs.csv"):
        assert tables1[name] != tables0[name], name
    prov = json.loads((out / "provenance.json").read_text())
    man = json.loads((out / "manifest.json").read_text())
    assert prov["code_version"] == man["code_version"]
    from pegvib_opt.runs import _io

    assert _io.verify(out) == []
