"""Keyed chunk runner (local processes or Dask) and deterministic Optuna resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.runs import identity, parallel

ROOT = Path(__file__).resolve().parents[1]
CALLS: list[tuple] = []


def toy(a: int, b: int, scale: float) -> np.ndarray:
    CALLS.append((a, b, scale))
    return np.arange(a, b) * scale


def test_run_chunks_caches_each_chunk_and_recomputes_only_changed_ones(tmp_path, monkeypatch):
    CALLS.clear()
    args = [(i, i + 4, 1.5) for i in range(0, 20, 4)]
    first = parallel.run_chunks(toy, args, cache_dir=tmp_path)
    assert len(CALLS) == 5
    again = parallel.run_chunks(toy, args, cache_dir=tmp_path)
    assert len(CALLS) == 5 and all((x == y).all() for x, y in zip(first, again, strict=True))
    args[2] = (8, 12, 2.0)  # one chunk's parameter changed
    parallel.run_chunks(toy, args, cache_dir=tmp_path)
    assert CALLS[5:] == [(8, 12, 2.0)]
    monkeypatch.setattr(identity, "code_hash", lambda: "0" * 64)  # an edited package
    parallel.run_chunks(toy, args, cache_dir=tmp_path)
    assert len(CALLS) == 11


def test_run_chunks_kill_loses_at_most_the_chunk_in_flight(tmp_path):
    """A child computing 6 slow chunks is killed in the middle: the rerun only
    computes the chunks that had not finished."""
    script = tmp_path / "child.py"
    script.write_text(
        "import sys, time\n"
        "from pegvib_opt.runs.parallel import run_chunks\n"
        "def slow(i):\n"
        "    print('start', i, flush=True); time.sleep(0.3); return i * i\n"
        "if __name__ == '__main__':\n"
        "    print(run_chunks(slow, [(i,) for i in range(6)], cache_dir=sys.argv[1]), flush=True)\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    p = subprocess.Popen([sys.executable, str(script), str(tmp_path / "c")], env=env,
                         stdout=subprocess.PIPE, text=True)
    for _ in range(3):
        line = p.stdout.readline()
    assert line.strip() == "start 2"
    p.send_signal(signal.SIGKILL)
    p.wait()
    r = subprocess.run([sys.executable, str(script), str(tmp_path / "c")], env=env,
                       capture_output=True, text=True, check=True)
    starts = [ln for ln in r.stdout.splitlines() if ln.startswith("start")]
    assert starts == ["start 2", "start 3", "start 4", "start 5"]
    assert r.stdout.splitlines()[-1] == "[0, 1, 4, 9, 16, 25]"


def test_results_do_not_depend_on_worker_count(tmp_path):
    args = [(i, i + 3, 0.5) for i in range(0, 30, 3)]
    one = parallel.run_chunks(toy, args, n_jobs=1)
    two = parallel.run_chunks(toy, args, n_jobs=2)
    assert all(a.tobytes() == b.tobytes() for a, b in zip(one, two, strict=True))


def test_bad_backend_options_are_clear_errors():
    with pytest.raises(ParameterError, match="n_jobs"):
        parallel.run_chunks(toy, [(0, 1, 1.0)], n_jobs=0)
    with pytest.raises(ParameterError, match="dask_scheduler"):
        with parallel.use_dask("localhost:8786"):
            pass


def test_dask_cluster_gives_byte_identical_csvs(tmp_path):
    distributed = pytest.importorskip("distributed", reason="the 'distributed' extra is not installed")
    sys.path.insert(0, str(ROOT / "tests"))
    from integrity_study import tiny_config, write_config

    from pegvib_opt.workflows.frequency_ratio import main

    cfg = tiny_config()
    cfg["optuna"]["ratios"] = []  # Optuna has no chunks; keep the test about grids
    path = write_config(tmp_path / "study.toml", cfg)
    assert main(["--config", str(path), "--out", str(tmp_path / "local"), "--no-progress"]) == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        rc = main(["--config", str(path), "--out", str(tmp_path / "dask"), "--no-progress",
                   "--dask-scheduler", cluster.scheduler_address])
        assert rc == 0
        assert cluster.scheduler.transition_counter > 0  # the chunks did run on the cluster
    local = sorted((tmp_path / "local").glob("*.csv"))
    assert len(local) >= 5
    for f in local:
        assert f.read_bytes() == (tmp_path / "dask" / f.name).read_bytes(), f.name


def _worker(storage: str, log: Path, n: int):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, str(ROOT / "tests" / "integrity_worker.py"), storage,
                             str(log), str(n), "3", "0.05"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _complete(journal: Path) -> list[tuple]:
    import optuna
    from optuna.trial import TrialState

    from pegvib_opt.search.optuna_search import make_storage

    st = make_storage(str(journal))
    (s,) = optuna.get_all_study_summaries(st)
    study = optuna.load_study(study_name=s.study_name, storage=st)
    return [(t.params["k"], t.params["theta_deg"], t.value)
            for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]


def test_killed_and_resumed_worker_ends_with_the_uninterrupted_trials(tmp_path):
    n = 14
    ref = tmp_path / "ref.journal"
    p = _worker(str(ref), tmp_path / "ref.log", n)
    assert p.wait(timeout=300) == 0
    journal, log = tmp_path / "run.journal", tmp_path / "run.log"
    p = _worker(str(journal), log, n)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:  # kill in the middle of the 8th evaluation
        lines = log.read_text().splitlines() if log.exists() else []
        if len(lines) >= 15 and lines[-1].startswith("start"):
            break
        time.sleep(0.005)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert len(_complete(journal)) < n
    p = _worker(str(journal), log, n)
    assert p.wait(timeout=300) == 0
    assert _complete(journal) == _complete(ref)


def test_engagement_monte_carlo_cached_and_same_on_dask(tmp_path):
    """The chapter-4 Monte Carlo through run_chunks: the CSV from a Dask LocalCluster is
    byte-identical to n_jobs=1, and a rerun with a cache folder computes nothing."""
    distributed = pytest.importorskip("distributed", reason="the 'distributed' extra is not installed")
    import pandas as pd

    from pegvib_opt.engagement import experiments as ex
    from pegvib_opt.engagement.params import BenchParams
    from pegvib_opt.engagement.strategy import StrategyParams
    from pegvib_opt.paths.trajectories import LissajousPath

    path = LissajousPath(3.999e-3, 3.999e-3, 3.984, 1.1, 0.0)
    kw = dict(half_x_m=5.59e-3, half_y_m=5.59e-3, n_trials=6, seed=11, t_max_s=10.0, batch=2)
    bp, sp = BenchParams(), StrategyParams()
    local = ex.monte_carlo(bp, path, sp, n_jobs=1, cache_dir=tmp_path / "c", **kw)
    assert len(list((tmp_path / "c").rglob("*.npz"))) == 3
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        with parallel.use_dask(cluster.scheduler_address):
            on_dask = ex.monte_carlo(bp, path, sp, n_jobs=1, **kw)
        assert cluster.scheduler.transition_counter > 0
    a, b = tmp_path / "local.csv", tmp_path / "dask.csv"
    local.to_csv(a, index=False)
    on_dask.to_csv(b, index=False)
    assert a.read_bytes() == b.read_bytes()
    stored = []
    orig = parallel.store_value
    try:
        parallel.store_value = lambda p, k, v: stored.append(p) or orig(p, k, v)
        again = ex.monte_carlo(bp, path, sp, n_jobs=1, cache_dir=tmp_path / "c", **kw)
    finally:
        parallel.store_value = orig
    pd.testing.assert_frame_equal(again, local)
    assert stored == []  # every chunk came from the cache


_CHILD = """
import sys
from pegvib_opt.runs import parallel
from tests.test_integrity_parallel import _sleepy
parallel.guard_workers()
parallel.run_chunks(_sleepy, [(i, sys.argv[1]) for i in range(4)], n_jobs=2)
"""


def _sleepy(i, marks):
    import os
    import time

    Path(marks, str(os.getpid())).touch()  # this worker has imported pegvib_opt
    time.sleep(60)
    return i


def test_a_killed_study_leaves_no_worker_processes(tmp_path):
    """SIGKILL (which cannot be caught) of a process running chunks on loky workers: its
    workers notice they are orphaned and exit within seconds (they lived on before)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    psutil = pytest.importorskip("psutil")
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root))
    marks = tmp_path / "marks"
    marks.mkdir()
    p = subprocess.Popen([sys.executable, "-c", _CHILD, str(marks)], env=env, cwd=root)
    try:
        deadline = time.monotonic() + 60
        workers: list = []
        while time.monotonic() < deadline:
            kids = psutil.Process(p.pid).children(recursive=True)
            workers = [k for k in kids if "loky" in " ".join(k.cmdline())]
            if len(list(marks.iterdir())) >= 2:
                break
            time.sleep(0.5)
        assert len(workers) >= 2, "no loky workers started"
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=10)
        gone, alive = psutil.wait_procs(workers, timeout=15)
        assert alive == [], [w.pid for w in alive]
    finally:
        if p.poll() is None:
            p.kill()
