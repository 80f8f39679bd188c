"""Optuna studies in a background process (issue 12: the default study overlaps its
Optuna search with the maps and figures): the same trials as in the caller, finished
studies only read, and a background process that dies with its parent, failing its
running trial so that a rerun resumes at once with the uninterrupted run's trials."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.geometry import PegHole, Uncertainty
from pegvib_opt.search.frequency_search import SweepProblem
from pegvib_opt.search.optuna_search import (
    finished_k_theta,
    make_storage,
    optimise_k_theta,
    optimise_k_theta_many,
    start_k_theta_studies,
)

ROOT = Path(__file__).resolve().parents[2]
KW = dict(k_range=(0.5, 1.5), theta_range_rad=(0.0, math.pi))


def _problems():
    tol = PegHole().tolerance_box()
    base = SweepProblem(tol, Uncertainty.symmetric_mm(5.59), omega_rad_s=4.0, t_max_s=60.0)
    return [base.with_ratio(2.0), base.with_ratio(3.5)]


def _states(journal: Path) -> list[tuple]:
    import optuna

    st = make_storage(str(journal))
    out = []
    for s in optuna.get_all_study_summaries(st):
        study = optuna.load_study(study_name=s.study_name, storage=st)
        out += [(t.number, t.state.name, t.params.get("k"), t.params.get("theta_deg"), t.value)
                for t in study.get_trials(deepcopy=False)]
    return out


def test_background_gives_the_trials_of_the_caller(tmp_path):
    probs, names = _problems(), ["bg-a", "bg-b"]
    fg = [optimise_k_theta(p, study_name=n, n_trials=40, seed=7,
                           storage=str(tmp_path / "fg.journal"), **KW)
          for p, n in zip(probs, names, strict=True)]
    journal = str(tmp_path / "bg.journal")
    bg = start_k_theta_studies(probs, names, n_trials=40, seed=7, storage=journal, **KW)
    assert bg.wait() == 0
    assert bg.completed == 80  # one tick per finished trial
    assert [finished_k_theta(p, study_name=n, n_trials=40, seed=7, storage=journal, **KW)
            for p, n in zip(probs, names, strict=True)] == fg
    # nothing left to start: no process
    again = start_k_theta_studies(probs, names, n_trials=40, seed=7, storage=journal, **KW)
    assert again.wait() is None


def test_finished_studies_are_read_without_worker_processes(tmp_path, monkeypatch):
    probs, names = _problems(), ["read-a", "read-b"]
    journal = str(tmp_path / "o.journal")
    first = optimise_k_theta_many(probs, names, n_trials=12, seed=1, storage=journal, n_jobs=1,
                                  **KW)
    import joblib

    def refuse(*a, **k):
        raise AssertionError("a finished study started worker processes")

    monkeypatch.setattr(joblib, "Parallel", refuse)
    assert optimise_k_theta_many(probs, names, n_trials=12, seed=1, storage=journal, n_jobs=2,
                                 **KW) == first
    assert finished_k_theta(probs[0], study_name="read-a", n_trials=13, seed=1,
                            storage=journal, **KW) is None  # a longer study is not finished


_PARENT = """
import sys, time
sys.path.insert(0, {root!r})
from tests.search.test_optuna_background import KW, _problems
from pegvib_opt.search.optuna_search import start_k_theta_studies
bg = start_k_theta_studies(_problems()[:1], ["killed"], n_trials={n}, seed=11,
                           storage={journal!r}, **KW)
print(bg._process.pid, flush=True)
time.sleep(600)
"""


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")  # a zombie has exited (only its parent can reap it)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_background_dies_with_its_parent_and_a_rerun_resumes_exactly(tmp_path):
    n = 160
    journal = tmp_path / "o.journal"
    parent = subprocess.Popen([sys.executable, "-c", _PARENT.format(root=str(ROOT), n=n,
                                                                    journal=str(journal))],
                              stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:  # past the random start-up trials (TPE at work)
        done = [s for s in (_states(journal) if journal.exists() else []) if s[1] == "COMPLETE"]
        if len(done) >= 40:
            break
        time.sleep(0.05)
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    t0 = time.monotonic()
    while _alive(child) and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    assert not _alive(child), "the background process outlived its parent"
    states = _states(journal)
    assert 40 <= sum(s[1] == "COMPLETE" for s in states) < n
    assert not any(s[1] == "RUNNING" for s in states)  # failed, not left to go stale
    res = optimise_k_theta(_problems()[0], study_name="killed", n_trials=n, seed=11,
                           storage=str(journal), **KW)
    ref = optimise_k_theta(_problems()[0], study_name="killed", n_trials=n, seed=11,
                           storage=str(tmp_path / "ref.journal"), **KW)

    def complete(r):
        return [t[1:4] for t in r.trials if t[4] == "COMPLETE"]

    assert complete(res) == complete(ref)
    assert (res.k, res.theta_rad, res.time_s) == (ref.k, ref.theta_rad, ref.time_s)


def test_cancel_stops_the_process_and_fails_its_trial(tmp_path):
    journal = tmp_path / "o.journal"
    bg = start_k_theta_studies(_problems()[:1], ["cancelled"], n_trials=100_000, seed=2,
                               storage=str(journal), **KW)
    t0 = time.monotonic()
    while not journal.exists() or len(_states(journal)) < 5:
        assert time.monotonic() - t0 < 120
        time.sleep(0.05)
    bg.cancel()
    assert bg._process.poll() is not None
    assert not any(s[1] == "RUNNING" for s in _states(journal))


def test_memory_storage_is_refused():
    with pytest.raises(ParameterError, match="storage must be"):
        start_k_theta_studies(_problems(), ["a", "b"], n_trials=5, seed=0, storage=None, **KW)


def test_killed_parent_leaves_no_process_even_before_its_first_trial(tmp_path):
    """The watch starts before any study is opened: a parent killed at once."""
    journal = tmp_path / "o.journal"
    parent = subprocess.Popen([sys.executable, "-c", _PARENT.format(root=str(ROOT), n=50,
                                                                    journal=str(journal))],
                              stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    t0 = time.monotonic()
    while _alive(child) and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    assert not _alive(child)


def test_a_failing_study_stops_its_background_process(tmp_path, monkeypatch):
    """An error in the study's own work (here: the examples section) ends the Optuna
    process too, before the error reaches the caller."""
    import pegvib_opt.workflows.frequency_ratio as fr
    from pegvib_opt.config import load_toml

    started = []
    real = fr.start_k_theta_studies

    def spy(*a, **k):
        started.append(real(*a, **k))
        return started[-1]

    def broken(s):
        raise RuntimeError("examples failed")

    monkeypatch.setattr(fr, "start_k_theta_studies", spy)
    monkeypatch.setattr(fr, "_section_examples", broken)
    cfg = load_toml(ROOT / "studies" / "frequency_ratio.toml")
    cfg["run"]["n_jobs"] = 2
    with pytest.raises(RuntimeError, match="examples failed"):
        fr.run(cfg, tmp_path / "out", progress=False)
    (bg,) = started
    assert bg._process.poll() is not None
    assert not any(s[1] == "RUNNING" for s in _states(tmp_path / "out" / "optuna.journal"))
