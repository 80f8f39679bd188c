"""The engagement Monte Carlo is resumable and backend-independent: its chunks of
trials (:func:`experiments.run_chunk`) run through :func:`pegvib_opt.parallel.run_chunks`,
each cached under a key of its parameters and the code, so a kill loses at most the
chunk in flight and a rerun recomputes only what is missing."""

import functools

import pandas as pd

from pegvib_opt.engagement import experiments as ex
from pegvib_opt.engagement.params import BenchParams
from pegvib_opt.engagement.strategy import StrategyParams
from pegvib_opt.paths.trajectories import LissajousPath
from pegvib_opt.runs import parallel

PATH = LissajousPath(3.999e-3, 3.999e-3, 3.984, 1.1, 0.0)
ARGS = (BenchParams(), PATH, StrategyParams(f_zs_n=44.0))
KW = dict(half_x_m=5.59e-3, half_y_m=5.59e-3, n_trials=7, seed=11, t_max_s=2.0, batch=2)


def test_rerun_recomputes_only_the_chunk_whose_cache_entry_is_gone(tmp_path, monkeypatch):
    calls = []
    real = ex.run_chunk

    @functools.wraps(real)  # same module and name, so the same cache key
    def counting(*args):
        calls.append(args)
        return real(*args)

    monkeypatch.setattr(ex, "run_chunk", counting)
    first = ex.monte_carlo(*ARGS, cache_dir=tmp_path, n_jobs=1, **KW)
    assert len(calls) == 4 and len(first) == 7  # chunks of 2, 2, 2, 1 trials
    entries = sorted((tmp_path / "chunks").rglob("*.npz"))
    assert len(entries) == 4
    again = ex.monte_carlo(*ARGS, cache_dir=tmp_path, n_jobs=1, **KW)
    assert len(calls) == 4  # everything came from the cache
    pd.testing.assert_frame_equal(again, first)

    victim = entries[2]
    victim.unlink()  # as if the run had been killed while this chunk was in flight
    third = ex.monte_carlo(*ARGS, cache_dir=tmp_path, n_jobs=1, **KW)
    assert len(calls) == 5  # exactly one chunk recomputed ...
    assert parallel.chunk_key(real, calls[-1]) == victim.stem  # ... the missing one
    assert victim.is_file()
    pd.testing.assert_frame_equal(third, first)
    # a changed parameter is a new key: nothing stale is reused
    ex.monte_carlo(*ARGS, cache_dir=tmp_path, n_jobs=1, **{**KW, "t_max_s": 2.5})
    assert len(calls) == 9


def test_one_and_two_workers_give_byte_identical_trials(tmp_path):
    one = ex.monte_carlo(*ARGS, n_jobs=1, **KW)
    two = ex.monte_carlo(*ARGS, n_jobs=2, cache_dir=tmp_path, **KW)
    assert one.to_csv(index=False) == two.to_csv(index=False)
    assert one["outcome"].nunique() >= 1 and len(one) == 7
