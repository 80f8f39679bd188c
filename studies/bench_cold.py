"""Cold-start benchmark (``make bench``, issue 25): every figure measured in this run for
this tree and for the baseline commit of the issue (``BASELINE``, checked out once as a
detached git worktree), printed as new / old.

CPU time is user + sys of the command and every process it waited for (the
background Optuna process, joblib workers), so figures hold on a loaded machine;
wall times are printed beside them. Figures:

1. ``pegvib-opt engage --help`` (the parser): CPU, best of ``--repeat``.
2. One ``pegvib-opt engage --json`` with warm kernel caches: CPU, best of ``--repeat``.
3. The frequency-ratio Optuna searches (the study's own configuration in each tree, in
   memory): CPU of the sampler alone (TPE's methods, timed) and of the whole search,
   and each ratio's best against the study's dense grid (tie set: equal to the grid's
   minimum to 1e-9; within 1 %).
3b. The chapter-3 kernels in evaluations per CPU second at the default resolution: the
   first-hit field, ``coverage_time`` (estimate only, and with each tree's default
   guaranteed bracket) and the paper kernel batched over a 100 x 100 (k, theta) grid.
4. ``studies/frequency_ratio.py`` into a fresh folder with warm kernels (a cold study).
5. The same on a fresh clone: an empty numba cache (``NUMBA_CACHE_DIR``), the study
   compiling its kernels; for this tree also ``pegvib-opt warmup`` then the study
   (what ``make study-frequency-ratio`` does on a fresh clone). ``--no-fresh`` skips it.

``python studies/bench_cold.py [--baseline DIR] [--repeat N] [--no-fresh]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
BASELINE = "0a36115"  # main at the start of issue 25

# the frequency-ratio Optuna searches of the study file of a tree, with TPE's own time
# measured; prints one JSON line (runs in a subprocess with that tree on PYTHONPATH)
_SAMPLER_PROBE = r"""
import json, math, sys, time, tempfile
import numpy as np
import optuna
from pathlib import Path
from pegvib_opt.schemas import load_study_config
try:
    from pegvib_opt.schemas.frequency_ratio import settings
except ImportError:  # the baseline tree (its settings lived beside the workflow)
    from pegvib_opt.workflows._frequency_ratio_config import settings
cfg = load_study_config("frequency_ratio", {})
s = settings(cfg, Path(tempfile.mkdtemp()), False)
plan = s.optuna_plan()
probs, kw = plan.problems, dict(plan.options)
oc = s.cfg["optuna"]
from pegvib_opt.search.optuna_search import optimise_k_theta
kw.pop("storage", None)
probs[0].sweep_time(1.1, 0.0)  # kernel loaded before timing
T = optuna.samplers.TPESampler
spent = [0.0]
def timed(name):
    f = getattr(T, name)
    def g(*a, **k):
        c = time.process_time()
        try:
            return f(*a, **k)
        finally:
            spent[0] += time.process_time() - c
    setattr(T, name, g)
for name in ("sample_relative", "sample_independent", "infer_relative_search_space",
             "before_trial", "after_trial"):
    timed(name)
kg = np.arange(kw["k_range"][0], kw["k_range"][1] + 1e-9, oc["grid_k_step"])
tg = np.radians(np.arange(math.degrees(kw["theta_range_rad"][0]),
                          math.degrees(kw["theta_range_rad"][1]) + 1e-9, oc["grid_theta_step_deg"]))
K, TH = np.meshgrid(kg, tg, indexing="ij")
c0 = time.process_time()
res = [optimise_k_theta(p, study_name=f"bench-{i}", storage=None, **kw) for i, p in enumerate(probs)]
total = time.process_time() - c0
rows = []
for p, r in zip(probs, res):
    g = float(np.min(p.sweep_times(K, TH)))
    rows.append({"optuna_s": r.time_s, "grid_s": g, "rel": r.time_s / g - 1})
print(json.dumps({"sampler_cpu_s": spent[0], "search_cpu_s": total, "n_trials": kw["n_trials"],
                  "rows": rows}))
"""


# evaluations per CPU second of the chapter-3 kernels in a tree, at the default
# resolution (cells min(Tx, Ty)/40), on 200 random (k, theta); one JSON line
_RATE_PROBE = r"""
import json, math, time
import numpy as np
from pegvib_opt.geometry import PegHole, Uncertainty
try:
    from pegvib_opt.paths.trajectories import LissajousPath
except ImportError:  # the baseline tree
    from pegvib_opt.path import LissajousPath
from pegvib_opt.search.coverage import coverage_time, first_hit_times
from pegvib_opt.search.frequency_search import SweepProblem
T, U = PegHole().tolerance_box(), Uncertainty.symmetric_mm(5.59)
rng = np.random.default_rng(0)
paths = [LissajousPath(4e-3, 4e-3, 4.0, k, th)
         for k, th in zip(rng.uniform(0.5, 1.5, 200), rng.uniform(0, math.pi, 200))]
first_hit_times(paths[0], T, U)
coverage_time(paths[0], T, U, target_fraction=0.999)
def rate(fn, n):
    fn(0)
    c = time.process_time()
    for i in range(n):
        fn(i)
    return n / (time.process_time() - c)
out = {
  "field": rate(lambda i: first_hit_times(paths[i % 200], T, U, t_max_s=60.0), 300),
  "estimate": rate(lambda i: coverage_time(paths[i % 200], T, U, t_max_s=60.0,
                                           target_fraction=0.999, bracket=False), 300),
  "bracket": rate(lambda i: coverage_time(paths[i % 200], T, U, t_max_s=60.0,
                                          target_fraction=0.999), 60),
  "bracket_grid": rate(lambda i: coverage_time(paths[i % 200], T, U, t_max_s=60.0,
                                               target_fraction=0.999, rtol=None), 100)
                  if "rtol" in coverage_time.__code__.co_varnames else None,
}
prob = SweepProblem(T, U, omega_rad_s=4.0, t_max_s=60.0)
K, TH = np.meshgrid(np.linspace(0.5, 1.5, 100), np.radians(np.linspace(0, 180, 100)),
                    indexing="ij")
prob.sweep_times(K[:2, :2], TH[:2, :2])
c = time.process_time()
for _ in range(3):
    prob.sweep_times(K, TH)
out["paper"] = 3 * K.size / (time.process_time() - c)
print(json.dumps(out))
"""


def _env(tree: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(tree)
    env.update(extra)
    return env


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(tree: Path, args: list[str], **env) -> tuple[float, float, str]:
    """(CPU s of the process tree, wall s, stdout) of ``python args`` run in ``tree``."""
    c0, w0 = _cpu_children(), time.perf_counter()
    p = subprocess.run([sys.executable, *args], cwd=tree, env=_env(tree, **env),
                       capture_output=True, text=True)
    cpu, wall = _cpu_children() - c0, time.perf_counter() - w0
    if p.returncode != 0:
        raise RuntimeError(f"{args} in {tree} failed:\n{p.stderr[-2000:]}")
    return cpu, wall, p.stdout


def best(tree: Path, args: list[str], n: int) -> tuple[float, float]:
    runs = [run(tree, args)[:2] for _ in range(n)]
    return min(c for c, _ in runs), min(w for _, w in runs)


def baseline_tree(path: str | None) -> Path:
    if path:
        return Path(path)
    d = Path(tempfile.gettempdir()) / f"pegvib-bench-baseline-{BASELINE}"
    if not (d / "pegvib_opt").is_dir():
        subprocess.run(["git", "-C", str(HERE), "worktree", "add", "--detach", str(d), BASELINE],
                       check=True, capture_output=True)
    return d


def study(tree: Path, out: Path, **env) -> tuple[float, float]:
    cpu, wall, _ = run(tree, ["studies/frequency_ratio.py", "--out", str(out), "--no-progress"],
                       **env)
    return cpu, wall


def line(label: str, new: float, old: float, unit: str = "s CPU", extra: str = "") -> None:
    f = ".2f" if max(abs(new), abs(old)) < 1000 else ".0f"
    print(f"  {label:48s} new {new:7{f}}  old {old:7{f}} {unit:6s} new/old {new / old:5.2f}"
          f"{'  ' + extra if extra else ''}", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help=f"a checkout of {BASELINE} (default: a git worktree "
                    "made once in the temporary folder)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-fresh", action="store_true", help="skip the fresh-clone figures")
    a = ap.parse_args()
    new, old = HERE, baseline_tree(a.baseline)
    print(f"cold-start benchmark: this tree vs {BASELINE} ({old}); cores {os.cpu_count()}, "
          f"load {os.getloadavg()[0]:.1f}", flush=True)
    for tree in (new, old):  # warm both trees' kernel caches (not timed)
        run(tree, ["-m", "pegvib_opt.cli", "engage", "--json"])
        run(tree, ["-m", "pegvib_opt.cli", "sweep-time", "--json"])

    print(f"1-2. command line (best of {a.repeat}; targets: --help <= 0.3 s, engage <= 0.4 s "
          "CPU)")
    h = [best(t, ["-m", "pegvib_opt.cli", "engage", "--help"], a.repeat) for t in (new, old)]
    line("pegvib-opt engage --help", h[0][0], h[1][0])
    e = [best(t, ["-m", "pegvib_opt.cli", "engage", "--json"], a.repeat) for t in (new, old)]
    line("pegvib-opt engage --json (warm caches)", e[0][0], e[1][0])

    print("3. frequency-ratio Optuna searches, in memory (target: sampler CPU <= 1/5, each "
          "ratio in the grid's tie set or within 1 %)")
    probe = {}
    for name, tree in (("new", new), ("old", old)):
        probe[name] = json.loads(run(tree, ["-c", _SAMPLER_PROBE])[2].strip().splitlines()[-1])
    line("TPE sampler CPU (all ratios)", probe["new"]["sampler_cpu_s"],
         probe["old"]["sampler_cpu_s"])
    line("whole search CPU (sampler, trials, objective)", probe["new"]["search_cpu_s"],
         probe["old"]["search_cpu_s"],
         extra=f"trials per ratio {probe['new']['n_trials']} vs {probe['old']['n_trials']}")
    for name in ("new", "old"):
        rel = [r["rel"] for r in probe[name]["rows"]]
        ties = sum(x <= 1e-9 for x in rel)
        within = sum(x <= 0.01 for x in rel)
        print(f"     {name}: gap to the grid's best per ratio "
              f"{', '.join(f'{100 * x:.1f} %' for x in rel)}; in the tie set {ties}/{len(rel)}, "
              f"within 1 % {within}/{len(rel)}", flush=True)

    print("3b. chapter-3 kernels, evaluations per CPU second at the default resolution "
          "(target: coverage field >= 5x)")
    rates = {name: json.loads(run(tree, ["-c", _RATE_PROBE])[2].strip().splitlines()[-1])
             for name, tree in (("new", new), ("old", old))}
    for key, label in (("field", "first-hit field (first_hit_times)"),
                       ("estimate", "coverage_time, estimate (bracket=False)"),
                       ("bracket", "coverage_time, guaranteed bracket (default)"),
                       ("paper", "paper kernel, batched (100 x 100 k-theta)")):
        line(label, rates["new"][key], rates["old"][key], unit="eval/s")
    if rates["new"].get("bracket_grid"):
        print(f"     new: coverage_time with the grid's bracket only (rtol=None, as the old "
              f"default): {rates['new']['bracket_grid']:.0f} eval/s = "
              f"{rates['new']['bracket_grid'] / rates['old']['bracket']:.2f}x the old "
              "default bracket (the new default refines it to 1 %)", flush=True)

    print("4. frequency-ratio study, fresh output folder, warm kernels (target <= 6 s)")
    with tempfile.TemporaryDirectory() as tmp:
        s = [study(t, Path(tmp) / f"fr-{i}") for i, t in enumerate((new, old))]
    line("study CPU (all processes)", s[0][0], s[1][0])
    line("study wall", s[0][1], s[1][1], unit="s wall",
         extra=f"(load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")

    if not a.no_fresh:
        print("5. fresh clone: empty kernel cache (target: study phase <= 10 s with "
              "compilation)")
        with tempfile.TemporaryDirectory() as tmp:
            f = []
            for i, t in enumerate((new, old)):
                cache = str(Path(tmp) / f"numba-{i}")
                f.append(study(t, Path(tmp) / f"fresh-{i}", NUMBA_CACHE_DIR=cache))
            line("first study, compiling its kernels: CPU", f[0][0], f[1][0])
            line("first study, compiling its kernels: wall", f[0][1], f[1][1], unit="s wall")
            cache = str(Path(tmp) / "numba-warmup")
            wc, ww, _ = run(new, ["-m", "pegvib_opt.cli", "warmup", "--quiet"],
                            NUMBA_CACHE_DIR=cache)
            sc, sw = study(new, Path(tmp) / "fresh-warm", NUMBA_CACHE_DIR=cache)
            print(f"  new: pegvib-opt warmup (make, after install) {wc:6.2f} s CPU "
                  f"{ww:6.2f} s wall; then the study {sc:6.2f} s CPU {sw:6.2f} s wall "
                  f"(old study phase {f[1][0]:.2f} s CPU: new/old {sc / f[1][0]:.2f})",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
