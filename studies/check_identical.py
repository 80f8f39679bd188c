"""Check that a change leaves every study's CSVs byte-identical (issue 18).

Run every study, shrunk by the same ``--set`` overrides, from two source trees, then
compare every CSV below the two output folders::

    python studies/check_identical.py run /tmp/base /tmp/out-base      # e.g. a worktree of main
    python studies/check_identical.py run .         /tmp/out-branch
    python studies/check_identical.py diff /tmp/out-base /tmp/out-branch

``diff`` compares the files byte for byte; a file that differs is compared again with
the wall-clock columns (:data:`WALL_CLOCK`) dropped, and reported as "same except
wall-clock" when only those differ. Exit status 1 when any CSV differs otherwise or
exists on one side only.
"""

from __future__ import annotations

import csv
import io
import os
import subprocess
import sys
import time
from pathlib import Path

#: study script -> the --set overrides that shrink it (the same on both sides)
SHRINK: dict[str, list[str]] = {
    "frequency_ratio": ["run.n_jobs=1"],
    "impact": ["grid.n=15", "claims.n_random=40", "comparison.n_radius=11",
               "comparison.n_phi=12", "comparison.n_check=72"],
    "placement": ["configuration.grid_n=7", "configuration.n_starts=2",
                  "configuration.pareto_points=4", "placement.map_n_xy=7",
                  "placement.map_n_theta4=4", "placement.n_phi=8", "placement.n_starts=2",
                  "placement.check_n_phi=72"],
    "engagement": ["run.n_jobs=1", "monte_carlo.n_trials=20", "monte_carlo.n_ablation_trials=10",
                   "readings.n_trials=4", "convergence.n_trials=4", "sensitivity.n_trials=4",
                   "compliance.n_records=12", "compliance.n_few_seeds=3"],
    "strategies": ["run.n_jobs=1", "optuna.n_trials=4", "optuna.verify_starts=1",
                   "optuna.verify_local=2", "bench.n_trials=[10, 10]", "bench.paper_n_trials=10",
                   "bench.n_jobs=1", "study.ratios=[3.516]", "study.resolution_div=20"],
    "codesign": ["run.n_jobs=1", "optuna.n_trials=20", "optuna.population_size=10",
                 "optuna.polish_trials=2", "optuna.polish_nm_evals=2", "optuna.polish_restarts=1",
                 "verify.n_sobol=16", "verify.n_random_placement=8", "bench.n_trials=10",
                 "bench.n_knees=1", "impact.n_phi=12", "placement.n_phi=8"],
}

#: columns that hold a wall-clock time (they differ between any two runs)
WALL_CLOCK = {"solve_time_s", "mean_solve_time_s", "wall_time_s", "wall_s", "elapsed_s", "time_s_wall",
              "datetime_start", "datetime_complete", "duration"}


def run(root: Path, out: Path, studies: list[str]) -> int:
    env = dict(os.environ, PYTHONPATH=str(root))
    rc = 0
    for name in studies:
        cmd = [sys.executable, str(root / "studies" / f"{name}.py"), "--out", str(out / name),
               "--no-progress", "--quiet"]
        for s in SHRINK[name]:
            cmd += ["--set", s]
        t0 = time.perf_counter()
        r = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True)
        print(f"{name}: exit {r.returncode} in {time.perf_counter() - t0:.0f} s", flush=True)
        if r.returncode:
            print(r.stderr[-3000:], file=sys.stderr)
            rc = 1
    return rc


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return [{k: v for k, v in row.items() if k not in WALL_CLOCK}
                for row in csv.DictReader(io.StringIO(fh.read()))]


def diff(a: Path, b: Path) -> int:
    fa = {p.relative_to(a) for p in a.rglob("*.csv") if ".cache" not in p.parts}
    fb = {p.relative_to(b) for p in b.rglob("*.csv") if ".cache" not in p.parts}
    bad = 0
    per: dict[str, list[str]] = {}
    for rel in sorted(fa | fb):
        study = rel.parts[0]
        if rel not in fa or rel not in fb:
            per.setdefault(study, []).append(f"  {rel}: only in {'B' if rel in fb else 'A'}")
            bad += 1
            continue
        if (a / rel).read_bytes() == (b / rel).read_bytes():
            per.setdefault(study, []).append(f"  {rel}: identical")
        elif _rows(a / rel) == _rows(b / rel):
            per.setdefault(study, []).append(f"  {rel}: identical except wall-clock columns")
        else:
            per.setdefault(study, []).append(f"  {rel}: DIFFERS")
            bad += 1
    for study, lines in per.items():
        n_diff = sum("DIFFERS" in x or "only in" in x for x in lines)
        print(f"{study}: {len(lines)} CSVs, {n_diff} differ")
        for x in lines:
            if "identical" != x.split(": ")[-1] or n_diff:
                print(x)
    return 1 if bad else 0


def main(argv: list[str]) -> int:
    if len(argv) >= 3 and argv[0] == "run":
        return run(Path(argv[1]).resolve(), Path(argv[2]).resolve(), argv[3:] or list(SHRINK))
    if len(argv) == 3 and argv[0] == "diff":
        return diff(Path(argv[1]), Path(argv[2]))
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
