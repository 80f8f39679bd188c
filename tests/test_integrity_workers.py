"""Many workers on one Optuna study: a journal file and a real PostgreSQL server.

Three worker processes share a study; one is SIGKILLed in the middle of a trial. The
study must end with exactly n_trials COMPLETE trials, no worker may crash, nothing may
be evaluated twice except the killed trial, and that one must be retried only after
its heartbeat lapsed (grace period 2 s in the worker script).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "tests" / "integrity_worker.py"
N = 16
GRACE_S = 2


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env


def _start(storage: str, log: Path, n: int = N, seed: int = 7, sleep_s: float = 0.05):
    return subprocess.Popen([sys.executable, str(SCRIPT), storage, str(log), str(n), str(seed),
                             str(sleep_s)], env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _log_lines(log: Path) -> list[tuple[str, int, str, str]]:
    if not log.exists():
        return []
    out = []
    for line in log.read_text().splitlines():
        parts = line.split()
        if len(parts) == 4:
            out.append((parts[0], int(parts[1]), parts[2], parts[3]))
    return out


def _kill_one_mid_trial(procs, log: Path, timeout_s: float = 60.0):
    """SIGKILL a worker that has started an evaluation and not ended it."""
    pids = {p.pid: p for p in procs}
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        lines = _log_lines(log)
        if sum(1 for ln in lines if ln[0] == "end") >= 4:
            open_evals = Counter()
            for kind, pid, k, th in lines:
                open_evals[(pid, k, th)] += 1 if kind == "start" else -1
            for (pid, k, th), c in open_evals.items():
                if c > 0 and pid in pids:
                    os.kill(pid, signal.SIGKILL)
                    return pids[pid], (k, th)
        time.sleep(0.005)
    raise AssertionError("no worker was caught mid-trial")


def _check_study(storage_obj, log: Path, killed_params):
    import optuna
    from optuna.trial import TrialState

    (summary,) = optuna.get_all_study_summaries(storage_obj)
    study = optuna.load_study(study_name=summary.study_name, storage=storage_obj)
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    assert len(complete) == N
    stale = [t for t in trials if t.state == TrialState.FAIL and not t.user_attrs.get("surplus")]
    assert len(stale) == 1, [(t.number, t.state, t.user_attrs) for t in trials]
    retry = [t for t in complete if t.system_attrs.get("failed_trial") == stale[0].number]
    assert len(retry) == 1 and retry[0].params == stale[0].params
    # retried only after the heartbeat lapsed: the retry starts >= grace after the kill
    last_beat = max(stale[0].datetime_start.timestamp(),
                    float(stale[0].system_attrs.get("pegvib_opt:heartbeat", 0.0)))
    assert retry[0].datetime_start.timestamp() - last_beat >= GRACE_S - 0.5
    lines = _log_lines(log)
    starts = Counter((k, th) for kind, _, k, th in lines if kind == "start")
    ends = Counter((k, th) for kind, _, k, th in lines if kind == "end")
    # every evaluation once, except the killed one: started twice, finished once
    assert sum(ends.values()) == N and all(c == 1 for c in ends.values())
    twice = [p for p, c in starts.items() if c > 1]
    assert twice == [killed_params] and starts[killed_params] == 2
    assert sum(starts.values()) == N + 1


def _run_three_and_kill(storage: str, log: Path):
    procs = [_start(storage, log) for _ in range(3)]
    try:
        victim, params = _kill_one_mid_trial(procs, log)
        for p in procs:
            out, err = p.communicate(timeout=120)
            if p is not victim:
                assert p.returncode == 0, err[-2000:]
                assert out.split()[-1] == str(N)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    return params


def test_three_workers_on_a_journal_file(tmp_path):
    from pegvib_opt.search.optuna_search import make_storage

    journal = tmp_path / "study.journal"
    log = tmp_path / "evals.log"
    params = _run_three_and_kill(str(journal), log)
    _check_study(make_storage(str(journal)), log, params)


# ----------------------------------------------------------------------- PostgreSQL
PG_BIN = Path("/usr/local/bin")


def _pg_binaries_present() -> bool:
    return all((PG_BIN / b).exists() for b in ("initdb", "pg_ctl", "postgres"))


@pytest.fixture
def postgres_url():
    """A throw-away PostgreSQL server on a Unix socket in a temporary folder (run as the
    ``postgres`` user when we are root, since the server refuses to run as root)."""
    if not _pg_binaries_present():
        pytest.skip("no PostgreSQL binaries (initdb, pg_ctl, postgres) in /usr/local/bin")
    pytest.importorskip("psycopg2", reason="the 'distributed' extra (psycopg2) is not installed")
    import tempfile

    # under /tmp itself: pytest's own folders are private to root (mode 700)
    base = Path(tempfile.mkdtemp(prefix="pegvib-pg-"))
    data, sock = base / "data", base / "sock"
    sock.mkdir()
    prefix: list[str] = []
    if os.geteuid() == 0:
        runuser = shutil.which("runuser")
        if runuser is None:
            shutil.rmtree(base)
            pytest.skip("running as root and no runuser to start PostgreSQL as 'postgres'")
        prefix = [runuser, "-u", "postgres", "--"]
        for d in (base, sock):
            shutil.chown(d, "postgres")
            os.chmod(d, 0o777)
    subprocess.run(prefix + [str(PG_BIN / "initdb"), "-D", str(data), "-A", "trust", "-U",
                             "postgres", "--no-sync"], check=True, capture_output=True)
    opts = f"-k {sock} -c listen_addresses='' -c fsync=off -p 5432"
    subprocess.run(prefix + [str(PG_BIN / "pg_ctl"), "-D", str(data), "-o", opts, "-w", "-l",
                             str(base / "pg.log"), "start"], check=True, capture_output=True)
    try:
        yield f"postgresql+psycopg2://postgres@/postgres?host={sock}&port=5432"
    finally:
        subprocess.run(prefix + [str(PG_BIN / "pg_ctl"), "-D", str(data), "-m", "immediate",
                                 "stop"], capture_output=True)
        shutil.rmtree(base, ignore_errors=True)


def test_the_readme_url_form_opens_on_the_real_server(postgres_url):
    """``postgresql://user@host/db`` (the README's form: no driver named) works with the
    project's extras on the suite's own PostgreSQL server."""
    import optuna

    from pegvib_opt.runs.optuna_storage import make_storage, normalise_url

    readme_form = postgres_url.replace("postgresql+psycopg2://", "postgresql://")
    assert normalise_url(readme_form).startswith("postgresql+psycopg2://")
    st = make_storage(readme_form)
    optuna.create_study(study_name="readme-form", storage=st).optimize(
        lambda t: t.suggest_float("x", 0, 1), n_trials=2)
    assert optuna.get_all_study_names(make_storage(readme_form)) == ["readme-form"]


def test_three_workers_on_a_real_postgresql_server(postgres_url, tmp_path):
    from pegvib_opt.search.optuna_search import make_storage

    log = tmp_path / "evals.log"
    params = _run_three_and_kill(postgres_url, log)
    _check_study(make_storage(postgres_url), log, params)


def test_search_workers_then_the_study_collects(tmp_path):
    """Three `pegvib-opt search-worker` processes fill the study file's Optuna searches;
    the study command with the same --storage only reads them."""
    import optuna
    import pandas as pd

    from pegvib_opt.search.optuna_search import make_storage

    sys.path.insert(0, str(ROOT / "tests"))
    from integrity_study import tiny_config, write_config

    cfg = tiny_config()
    cfg["optuna"].update({"ratios": [2.0, 3.0], "n_trials": 12})
    path = write_config(tmp_path / "study.toml", cfg)
    journal = tmp_path / "shared.journal"
    procs = [subprocess.Popen([sys.executable, "-m", "pegvib_opt.cli", "search-worker",
                               "--config", str(path), "--storage", str(journal),
                               "--no-progress"], env=_env(), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(3)]
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err[-2000:]
        assert out.count("12 trials complete") == 2
    st = make_storage(str(journal))
    names = sorted(s.study_name for s in optuna.get_all_study_summaries(st))
    assert len(names) == 2
    counts = {n: len(optuna.load_study(study_name=n, storage=st).get_trials()) for n in names}
    from pegvib_opt.workflows.frequency_ratio import main

    assert main(["--config", str(path), "--out", str(tmp_path / "out"), "--no-progress",
                 "--storage", str(journal)]) == 0
    st = make_storage(str(journal))
    assert sorted(s.study_name for s in optuna.get_all_study_summaries(st)) == names
    assert {n: len(optuna.load_study(study_name=n, storage=st).get_trials())
            for n in names} == counts  # collected, not extended
    opt = pd.read_csv(tmp_path / "out" / "optuna.csv")
    assert list(opt.n_trials) == [12, 12]


def _tiny_path(tmp_path: Path, name: str = "study.toml", **sweep) -> Path:
    sys.path.insert(0, str(ROOT / "tests"))
    from integrity_study import tiny_config, write_config

    cfg = tiny_config()
    cfg["optuna"].update({"ratios": [3.0], "n_trials": 6})
    cfg["sweep"].update(sweep)
    return write_config(tmp_path / name, cfg)


def _worker(path: Path, storage: str, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "search-worker", "--config",
                           str(path), "--storage", storage, "--no-progress", *extra],
                          env=_env(), capture_output=True, text=True, timeout=300)


def test_a_worker_with_another_definition_is_refused_naming_the_fields(tmp_path, capsys):
    import optuna

    from pegvib_opt.cli import main as cli_main
    from pegvib_opt.runs.optuna_storage import make_storage

    journal = str(tmp_path / "shared.journal")

    def worker(path, *extra):
        rc = cli_main(["search-worker", "--config", str(path), "--storage", journal,
                       "--no-progress", *extra])
        return rc, capsys.readouterr().err

    first = _tiny_path(tmp_path)
    assert worker(first)[0] == 0
    assert worker(first)[0] == 0  # the same definition joins (nothing left to do)
    changed = _tiny_path(tmp_path, "changed.toml", t_max_s=50.0)
    rc, err = worker(changed)
    assert rc == 2 and "Traceback" not in err, err
    assert "different definition" in err and "t_max_s" in err, err
    assert len(optuna.get_all_study_names(make_storage(journal))) == 1  # nothing created
    assert worker(changed, "--new-study")[0] == 0
    assert len(optuna.get_all_study_names(make_storage(journal))) == 2


def test_passwords_are_redacted_in_every_file_a_run_writes(tmp_path):
    import json

    from pegvib_opt.runs import _io
    from pegvib_opt.runs.optuna_storage import redact
    from pegvib_opt.runs.provenance import Provenance, write_provenance
    from pegvib_opt.workflows._entry import prepare

    secret = "s3cr3t-Pa55"
    url = f"postgresql://user:{secret}@db.example/optuna"
    assert redact(url) == "postgresql://user:***@db.example/optuna"
    assert redact(f"x {url!r} y") == "x 'postgresql://user:***@db.example/optuna' y"
    out = tmp_path / "out"
    cfg, _ = prepare("study-frequency-ratio", None, [f"optuna.storage={json.dumps(url)}"], out)
    write_provenance(out, Provenance.stamp("frequency_ratio", cfg))
    _io.write_manifest(out, files=list(out.iterdir()))
    texts = {p.name: p.read_text() for p in out.iterdir() if p.is_file()}
    assert set(texts) >= {"effective_config.toml", "provenance.json", "manifest.json"}
    assert all(secret not in t for t in texts.values())
    assert all("user:***@db.example" in t for t in texts.values())


@pytest.mark.slow
def test_the_readme_url_form_works_and_passwords_are_never_written(postgres_url, tmp_path):
    """``postgresql://user@host/db`` (the README's form, no driver named) opens with the
    project's extras; a password in --storage appears as *** in every file and message."""
    import optuna

    from pegvib_opt.runs.optuna_storage import make_storage, normalise_url, redact

    readme_form = postgres_url.replace("postgresql+psycopg2://", "postgresql://")
    assert normalise_url(readme_form).startswith("postgresql+psycopg2://")
    assert optuna.get_all_study_names(make_storage(readme_form)) == []
    assert redact("postgresql://user:pw@host/db") == "postgresql://user:***@host/db"
    secret = "s3cr3t-Pa55"
    with_pw = readme_form.replace("postgres@", f"postgres:{secret}@")  # trust auth ignores it
    path = _tiny_path(tmp_path)
    r = _worker(path, with_pw)
    assert r.returncode == 0, r.stderr
    assert secret not in r.stdout + r.stderr
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "study-frequency-ratio",
                        "--config", str(path), "--out", str(out), "--no-progress",
                        "--storage", with_pw], env=_env(), capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert secret not in r.stdout + r.stderr
    files = [p for p in out.rglob("*") if p.is_file()]
    assert any(p.name == "effective_config.toml" for p in files)
    leaks = [p.name for p in files if secret.encode() in p.read_bytes()]
    assert leaks == []
    assert "postgres:***@" in (out / "effective_config.toml").read_text()
    # a wrong password on a server that checks it: the message names the URL redacted
    bad = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "search-worker", "--config",
                          str(path), "--storage",
                          f"postgresql://nobody:{secret}@/nodb?host=/nonexistent&port=1",
                          "--no-progress"], env=_env(), capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 2 and secret not in bad.stderr and "Traceback" not in bad.stderr
    assert "nobody:***@" in bad.stderr, bad.stderr
