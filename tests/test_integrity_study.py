"""A study you can trust after edits, kills and a second run: keyed recomputation,
atomic outputs and manifest, one run per folder (tiny frequency-ratio study)."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pegvib_opt.runs import _io, identity
from pegvib_opt.workflows.frequency_ratio import main

sys.path.insert(0, str(Path(__file__).resolve().parent))
from integrity_study import ROOT, tiny_config, write_config  # noqa: E402

CHILD = ROOT / "tests" / "integrity_study.py"
STATE = (".journal", ".lock")


def _run(cfg: dict, out: Path, tmp: Path) -> int:
    return main(["--config", str(write_config(tmp / "study.toml", cfg)), "--out", str(out),
                 "--no-progress"])


def _outputs(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in out.iterdir()
            if p.is_file() and not p.name.startswith(".") and not p.name.endswith(STATE)}


def _mtimes(out: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in out.iterdir()
            if p.is_file() and not p.name.startswith(".")}


def _chunks(out: Path) -> set[str]:
    return {p.name for p in (out / ".cache" / "chunks").rglob("*.npz")}


def _studies(out: Path) -> list[str]:
    import optuna

    from pegvib_opt.search.optuna_search import make_storage

    return sorted(s.study_name for s in
                  optuna.get_all_study_summaries(make_storage(str(out / "optuna.journal"))))


RUN_RECORDS = ("provenance.json", "effective_config.toml")  # time stamps, config path


def _manifest_files(out: Path) -> dict:
    files = json.loads((out / "manifest.json").read_text())["files"]
    return {k: v for k, v in files.items() if k not in RUN_RECORDS}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of the tiny study."""
    tmp = tmp_path_factory.mktemp("ref")
    out = tmp / "out"
    assert _run(tiny_config(), out, tmp) == 0
    return out


def test_manifest_lists_every_output_and_detects_changes(reference, tmp_path):
    man = json.loads((reference / "manifest.json").read_text())
    assert set(man["files"]) == set(_outputs(reference)) - {"manifest.json"}
    assert man["state_files"] == ["optuna.journal"]
    assert man["provenance"]["study"] == "frequency_ratio"
    assert man["code_version"] == identity.code_version()
    assert _io.verify(reference) == []
    # a copy with one CSV cut short at a row boundary is an incomplete run
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(reference, copy)
    csv = copy / "fig3_8_map.csv"
    lines = csv.read_bytes().splitlines(keepends=True)
    csv.write_bytes(b"".join(lines[: len(lines) // 2]))
    assert any("fig3_8_map.csv" in b for b in _io.verify(copy))
    (copy / "manifest.json").unlink()
    assert "no manifest.json" in _io.verify(copy)[0]
    r = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "verify-results", str(copy),
                        str(reference)], capture_output=True, text=True)
    assert r.returncode == 1 and "INCOMPLETE" in r.stdout and f"{reference}: complete" in r.stdout


def test_one_parameter_changed_recomputes_exactly_that(reference, tmp_path):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(reference, out)
    before, chunks0, studies0 = _outputs(out), _chunks(out), _studies(out)
    mt0 = _mtimes(out)
    cfg = tiny_config()
    cfg["maps"]["fig3_10"]["half_mm"] = 5.0
    assert _run(cfg, out, tmp_path) == 0
    after = _outputs(out)
    new_chunks = _chunks(out) - chunks0
    # exactly the chunks of the changed map are new (one chunk each for the map and its
    # finer grid, from which the reproduction table's sensitivity column is computed)
    assert len(new_chunks) == 2
    assert _studies(out) == studies0  # the Optuna study does not depend on that map
    changed = {n for n in after if after[n] != before.get(n)}
    assert {"fig3_10_map.csv", "fig3_10_map_finer.csv", "fig3_10.png", "fig3_10.pdf"} <= changed
    assert changed <= {"fig3_10_map.csv", "fig3_10_map_finer.csv", "fig3_10.png", "fig3_10.pdf",
                       "reproduction.csv",
                       "reproduction.md", "engagement_time.csv", "engagement_time_cdf.png",
                       "engagement_time_cdf.pdf", "provenance.json", "manifest.json",
                       "effective_config.toml"}
    mt1 = _mtimes(out)
    for name in ("fig3_8.png", "fig3_8_map.csv", "fig3_12.pdf", "optuna.csv", "robust_k.png"):
        assert mt1[name] == mt0[name], f"{name} was rewritten although its inputs did not change"
    # ω changed (the example): every grid and the Optuna study are recomputed
    cfg["sweep"]["omega_rad_s"] = 8.0
    chunks1 = _chunks(out)
    assert _run(cfg, out, tmp_path) == 0
    assert len(_studies(out)) == len(studies0) + 1
    assert not (_chunks(out) - chunks1) <= set() and len(_chunks(out) - chunks1) >= 3
    import pandas as pd

    opt = pd.read_csv(out / "optuna.csv")
    assert (opt.omega_rad_s == 8.0).all()
    grid = pd.read_csv(out / "fig3_8_map.csv")
    assert (grid.omega_rad_s == 8.0).all()


def test_code_change_recomputes_everything(reference, tmp_path, monkeypatch):
    """A kernel edit changes the source hash; with it every cached chunk, table, figure and
    Optuna study is recomputed — the old numbers are never returned."""
    import shutil

    import numpy as np

    from pegvib_opt.search.frequency_search import SweepProblem

    # the source hash does see an edit of a kernel file
    src = tmp_path / "src"
    shutil.copytree(ROOT / "pegvib_opt" / "search", src / "search",
                    ignore=shutil.ignore_patterns("__pycache__"))
    h0 = identity.source_hash(src)
    assert identity.source_hash(src) == h0
    with (src / "search" / "_kernels.py").open("a") as fh:
        fh.write("\n# edited\n")
    assert identity.source_hash(src) != h0
    # an edited kernel (monkeypatched) plus the code hash it would have
    out = tmp_path / "out"
    shutil.copytree(reference, out)
    chunks0 = _chunks(out)
    orig = SweepProblem.sweep_times
    monkeypatch.setattr(SweepProblem, "sweep_times",
                        lambda self, k, th: np.minimum(orig(self, k, th), 7.5))
    monkeypatch.setattr(identity, "code_hash", lambda: "e" * 64)
    assert _run(tiny_config(), out, tmp_path) == 0
    assert not (_chunks(out) & chunks0) or len(_chunks(out) - chunks0) >= 3
    import pandas as pd

    grid = pd.read_csv(out / "fig3_8_map.csv")
    assert grid.sweep_time_s.max() <= 7.5
    assert pd.read_csv(reference / "fig3_8_map.csv").sweep_time_s.max() > 7.5


def test_second_run_into_a_busy_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "result.csv").write_text("a\n1\n")
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from filelock import FileLock; "
         f"l = FileLock({str(out / '.lock')!r}); l.acquire(); print('held', flush=True); "
         "time.sleep(60)"], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        mt = _mtimes(out)
        assert _run(tiny_config(), out, tmp_path) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "in use by another run" in err
        assert _mtimes(out) == mt and (out / "result.csv").read_text() == "a\n1\n"
        assert sorted(p.name for p in out.iterdir()) == [".lock", "result.csv"]
    finally:
        holder.kill()
        holder.wait()


def _child(cfg_path: Path, out: Path, pause_at: int | None = None):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    args = [sys.executable, str(CHILD), str(cfg_path), str(out)]
    if pause_at is not None:
        args.append(str(pause_at))
    return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _assert_nothing_partial(out: Path, ref: dict[str, bytes]) -> None:
    """Every file under a final name is complete: equal to the uninterrupted run's."""
    for name, data in _outputs(out).items():
        if name == "provenance.json":
            json.loads(data)
        elif name == "effective_config.toml":
            from pegvib_opt.config import tomllib

            tomllib.loads(data.decode())
        elif name == "manifest.json":
            assert _io.verify(out) == []
        else:
            assert data == ref[name], f"{name} is visible but differs from a complete run"


def test_sigkill_at_random_moments_then_rerun_equals_uninterrupted(reference, tmp_path):
    ref = _outputs(reference)
    cfg_path = write_config(tmp_path / "study.toml", tiny_config())
    out = tmp_path / "out"
    rng = random.Random(20261214)
    # two kills inside a write (temporary file half written), three at random times
    # kill moments within a complete run: its wall time plus the child's start-up
    t_full = json.loads((reference / "provenance.json").read_text())["wall_time_s"] + 2.0
    plan = [("write", 3), ("time", None), ("write", 12), ("time", None), ("time", None)]
    for kind, n in plan:
        if kind == "write":
            p = _child(cfg_path, out, pause_at=n)
            line = p.stdout.readline()
            assert line.startswith("MIDWRITE"), (line, p.stderr.read()[-2000:])
        else:
            p = _child(cfg_path, out)
            time.sleep(rng.uniform(0.3, 0.9) * t_full)
        p.send_signal(signal.SIGKILL)
        p.communicate(timeout=60)
        _assert_nothing_partial(out, ref)
        if kind == "write":
            assert any(q.name.endswith(".partial") for q in out.iterdir())
    p = _child(cfg_path, out)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err[-2000:]
    assert not any(q.name.endswith(".partial") for q in out.iterdir())
    final = _outputs(out)
    for name, data in ref.items():
        if name.endswith((".csv", ".md", ".png", ".pdf")):
            assert final[name] == data, name
    assert _manifest_files(out) == _manifest_files(reference)
    assert _io.verify(out) == []


@pytest.mark.parametrize("opt, value, needle", [
    ("--storage", "results.db", "ending in .journal"),
    ("--storage", "/no/such/folder/o.journal", "does not exist"),
    ("--dask-scheduler", "localhost:8786", "tcp://host:8786"),
])
def test_bad_storage_or_scheduler_fails_before_any_work(tmp_path, capsys, opt, value, needle):
    cfg_path = write_config(tmp_path / "study.toml", tiny_config())
    out = tmp_path / "out"
    assert main(["--config", str(cfg_path), "--out", str(out), "--no-progress", opt, value]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err
    assert not out.exists() or not any(p for p in out.iterdir() if not p.name.startswith("."))


def test_strategy_studies_are_keyed_by_definition_and_code(monkeypatch):
    """A strategy study resumed in the same storage after a code edit (or with another
    definition) is a new study: the old trials are never returned as the new answer."""
    import optuna

    from pegvib_opt.geometry import PegHole, Uncertainty
    from pegvib_opt.paths import RobotLimits, Scene
    from pegvib_opt.strategies.evaluate import StrategyObjective, optimise_strategy

    ph = PegHole()
    scene = Scene(Uncertainty.symmetric_mm(5.59), ph.tolerance_box(),
                  RobotLimits.from_peg_hole(ph, name="t"))
    st = optuna.storages.InMemoryStorage()
    obj = StrategyObjective("raster", scene, objective="p95", t_max_s=5.0)
    a = optimise_strategy(obj, n_trials=2, seed=1, storage=st, study_name="r")
    again = optimise_strategy(obj, n_trials=2, seed=1, storage=st, study_name="r")
    assert again.study_name == a.study_name  # same definition and code: resumed
    other = optimise_strategy(StrategyObjective("raster", scene, objective="p95", t_max_s=6.0),
                              n_trials=2, seed=1, storage=st, study_name="r")
    assert other.study_name != a.study_name
    monkeypatch.setattr(identity, "code_hash", lambda: "e" * 64)
    edited = optimise_strategy(obj, n_trials=2, seed=1, storage=st, study_name="r")
    assert edited.study_name not in (a.study_name, other.study_name)
    assert len(optuna.get_all_study_names(st)) == 3
