"""One progress view and the Python entry point (issue 24, items 2 and 4).

A reduced chapter-3 study runs once on the command line with stderr redirected to a
file: the file must hold one timestamped line per section with its time (and no
progress-bar debris). The same folder is then read back with ``load_results`` and
rerun with ``run_study``; the log module is tested on its own, in a pseudo-terminal
for the one-bar display."""

from __future__ import annotations

import dataclasses
import io
import logging
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import pegvib_opt
from pegvib_opt import ParameterError, load_results, run_study
from pegvib_opt.runs import log as rlog

ROOT = Path(__file__).resolve().parents[1]
LINE = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ (INFO|DEBUG|WARNING|ERROR) (.*)$")
SECTIONS = ["examples", "k-theta maps", "engagement times", "optuna", "reproduction"]


def reduced_frequency_ratio(path: Path) -> Path:
    """The packaged chapter-3 file on coarse grids, few trials, ratio and paths off."""
    import tomli_w

    from pegvib_opt.config import load_toml
    from pegvib_opt.schemas import packaged_config

    cfg = load_toml(packaged_config("frequency_ratio"))
    for m in cfg["maps"].values():
        m["k"] = [m["k"][0], m["k"][1], 0.1]
        m["theta_deg"] = [m["theta_deg"][0], m["theta_deg"][1], 45.0]
    cfg["coverage_map"].update({"k": [1.1, 1.2, 0.05], "theta_deg": [0.0, 60.0, 30.0]})
    cfg["ratio"]["enabled"] = False
    cfg["paths"]["enabled"] = False
    cfg["optuna"].update({"ratios": [3.0], "n_trials": 4, "grid_k_step": 0.1,
                          "grid_theta_step_deg": 45.0})
    cfg["sweep"]["resolution_div"] = 10
    cfg["run"]["n_jobs"] = 1
    path.write_text(tomli_w.dumps(cfg))
    return path


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("progress")
    cfg = reduced_frequency_ratio(d / "reduced.toml")
    out = d / "out"
    with open(d / "stderr.txt", "w") as err:
        p = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "study-frequency-ratio",
                            "--config", str(cfg), "--out", str(out)], stdout=subprocess.PIPE,
                           stderr=err, text=True, env=_env(), cwd=d, timeout=600)
    assert p.returncode == 0, (d / "stderr.txt").read_text()
    return d, cfg, out, (d / "stderr.txt").read_text()


def test_redirected_stderr_logs_one_line_per_section_with_its_time(cli_run):
    _, _, _, err = cli_run
    assert "\r" not in err and "it/s" not in err  # no progress bar drawn into a file
    lines = err.splitlines()
    assert lines and all(LINE.match(x) for x in lines), err
    done = [LINE.match(x).group(2) for x in lines if "' done in " in x]
    pat = re.compile(r"^study-frequency-ratio: section (\d)/(\d) '(.+)' done in (\d+\.\d) s")
    got = [pat.match(x).groups() for x in done]
    assert [g[2] for g in got] == SECTIONS  # each section once, in order
    assert [int(g[0]) for g in got] == list(range(1, 6)) and {g[1] for g in got} == {"5"}
    total = float(re.search(r"finished in (\d+\.\d) s \(5 sections\)", err).group(1))
    assert sum(float(g[3]) for g in got) <= total + 0.1 * len(got)


def test_quiet_prints_nothing_and_verbose_adds_the_section_starts(cli_run):
    d, cfg, out, _ = cli_run  # a warm rerun of the same folder
    base = [sys.executable, "-m", "pegvib_opt.cli", "study-frequency-ratio", "--config",
            str(cfg), "--out", str(out)]
    q = subprocess.run(base + ["--quiet"], capture_output=True, text=True, env=_env(), cwd=d,
                       timeout=600)
    assert q.returncode == 0 and q.stderr == ""
    v = subprocess.run(base + ["--verbose"], capture_output=True, text=True, env=_env(), cwd=d,
                       timeout=600)
    assert v.returncode == 0
    starts = re.findall(r"DEBUG study-frequency-ratio: section \d/5 '(.+)' started", v.stderr)
    assert starts == SECTIONS
    both = subprocess.run(base + ["-q", "-v"], capture_output=True, text=True, env=_env(),
                          cwd=d, timeout=60)
    assert both.returncode == 2 and "not allowed with" in both.stderr


def test_load_results_reads_the_folder_back(cli_run):
    _, _, out, _ = cli_run
    res = load_results(out)
    assert res.complete and res.status == "complete" and res.problems == ()
    assert res.study == "frequency_ratio" and res.provenance.study == "frequency_ratio"
    assert res.effective_config["optuna"]["n_trials"] == 4
    assert res.effective_config["sweep"]["resolution_div"] == 10
    for name in ("examples", "reproduction", "fig3_8_map"):
        assert isinstance(res.tables[name], pd.DataFrame) and len(res.tables[name])
    pd.testing.assert_frame_equal(res.tables["reproduction"],
                                  pd.read_csv(out / "reproduction.csv", keep_default_na=False,
                                              na_values=[""]))
    assert all(p.suffix == ".png" and p.is_file() for p in res.figures) and res.figures
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.status = "ok"
    with pytest.raises(TypeError):
        res.tables["x"] = pd.DataFrame()
    with pytest.raises(TypeError):
        res.effective_config["optuna"]["n_trials"] = 5
    t = res.table("examples")
    t.iloc[0, 0] = None  # a copy: the loaded table is untouched
    assert not res.tables["examples"].equals(t)
    with pytest.raises(ParameterError, match="table must be one of"):
        res.table("nope")


def test_run_study_is_the_command_line_from_python(cli_run):
    d, cfg, out, _ = cli_run
    res = run_study("frequency-ratio", config=cfg, overrides={"optuna.n_trials": 4}, out=out)
    assert isinstance(res, pegvib_opt.StudyResults) and res.complete
    eff = (out / "effective_config.toml").read_text()
    assert "--set optuna.n_trials=4" in eff
    with pytest.raises(ParameterError, match="study must be one of"):
        run_study("frequency", out=d / "x")
    with pytest.raises(ParameterError, match="optuna.n_trials"):
        run_study("frequency_ratio", config=cfg, overrides=["optuna.n_trials=-3"], out=d / "x")
    with pytest.raises(ParameterError, match="unknown key"):
        run_study("frequency_ratio", config=cfg, overrides={"optuna.n_trails": 3}, out=d / "x")
    with pytest.raises(ParameterError, match="string"):
        run_study("frequency_ratio", config=cfg, overrides=[("optuna.n_trials", 3)],
                  out=d / "x")
    with pytest.raises(ParameterError, match="config must be the path"):
        run_study("frequency_ratio", config={"optuna": {"n_trials": 3}}, out=d / "x")
    assert not (d / "x").exists()  # nothing written before the input is valid


def test_load_results_reports_killed_and_changed_runs(tmp_path):
    from pegvib_opt._tables import write_csv
    from pegvib_opt.runs import _io

    with pytest.raises(ParameterError, match="does not exist"):
        load_results(tmp_path / "nothere")
    _io.start_recording()
    df = pd.DataFrame({"name": ["NA", "None", "x"], "t_s": [1.5, np.inf, np.nan],
                       "ok": [True, False, True]})
    write_csv(df, tmp_path, "t")
    _io.write_manifest(tmp_path)
    res = load_results(tmp_path)
    assert res.complete and res.study is None and res.provenance is None
    t = res.tables["t"]
    assert list(t.name) == ["NA", "None", "x"]  # text stays text
    assert t.t_s[0] == 1.5 and np.isposinf(t.t_s[1]) and np.isnan(t.t_s[2])
    assert t.ok.dtype == bool
    (tmp_path / "t.csv").write_text("name,t_s,ok\nx,2,True\n")  # changed after the run
    res = load_results(tmp_path)
    assert res.status == "incomplete" and any("t.csv" in p for p in res.problems)
    (tmp_path / "manifest.json").unlink()  # a killed run: no manifest
    assert load_results(tmp_path).status == "incomplete"
    outside = tmp_path.parent / f"{tmp_path.name}-outside.csv"
    outside.write_text("secret\n1\n")
    (tmp_path / "link.csv").symlink_to(outside)  # a name leading out of the folder
    assert "link" not in load_results(tmp_path).tables


# ---------------------------------------------------------------------------- runs.log
def _square(x):
    return x * x


def test_sections_tasks_and_levels_in_the_log():
    from pegvib_opt.runs.parallel import run_chunks

    buf = io.StringIO()
    try:
        rlog.configure_logging(verbose=True, stream=buf)
        with rlog.study_progress("demo", show=True):  # not a terminal: no bar
            rlog.plan(["one", "two"])
            rlog.stage("one", total=3)
            for _ in range(3):
                rlog.advance()
            rlog.stage("two")
            assert run_chunks(_square, [(i,) for i in range(4)], desc="squares",
                              progress=True) == [0, 1, 4, 9]
        text = buf.getvalue()
        assert "demo: section 1/2 'one' done in" in text and ", 3 of 3" in text
        assert "demo: section 2/2 'two' done in" in text
        assert "DEBUG demo: two: squares in" in text and "demo: finished in" in text
        buf.truncate(0)
        buf.seek(0)
        rlog.configure_logging(quiet=True, stream=buf)
        with rlog.study_progress("demo"):
            rlog.stage("one")
            logging.getLogger("pegvib_opt.kernels").warning("a warning still shows")
        assert buf.getvalue().count("\n") == 1 and "WARNING a warning still shows" in buf.getvalue()
        with pytest.raises(ParameterError):
            rlog.configure_logging(quiet=True, verbose=True)
        logger = rlog.configure_logging(stream=buf)
        ours = [h for h in logger.handlers if isinstance(h, rlog._TqdmAwareHandler)]
        assert len(ours) == 1  # configuring again replaces its handler
    finally:
        logger = rlog.get_logger()
        for h in list(logger.handlers):
            if isinstance(h, rlog._TqdmAwareHandler):
                logger.removeHandler(h)
        logger.setLevel(logging.NOTSET)


@pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminal")
def test_one_bar_in_a_terminal(tmp_path):
    """In a terminal the study draws one bar: the chunks and Optuna trials inside a
    section count in it (their names in its postfix), they draw no bar of their own."""
    import pty

    script = tmp_path / "s.py"
    script.write_text(textwrap.dedent("""
        import time
        from pegvib_opt.runs import log
        from pegvib_opt.runs.parallel import run_chunks
        from tests.test_progress_and_api import _square
        log.configure_logging()
        with log.study_progress("demo", show=True):
            log.plan(["alpha", "beta"])
            log.stage("alpha")
            run_chunks(_square, [(i,) for i in range(3)], desc="squares", progress=True)
            log.stage("beta", total=2)
            for _ in range(2):
                time.sleep(0.05)
                log.advance()
    """))
    import fcntl
    import struct
    import termios

    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    p = subprocess.Popen([sys.executable, str(script)], stdin=follower, stdout=follower,
                         stderr=follower, env={**_env(), "COLUMNS": "120"}, cwd=ROOT)
    os.close(follower)
    chunks = []
    while True:
        try:
            b = os.read(leader, 4096)
        except OSError:
            break
        if not b:
            break
        chunks.append(b)
    assert p.wait(60) == 0
    out = b"".join(chunks).decode(errors="replace")
    assert "demo 1/2 alpha" in out and "demo 2/2 beta" in out  # the study's bar, by stage
    assert "squares" in out  # the chunks' name, inside the study's bar
    # every drawn bar line starts with the study's name: no second bar
    bars = [s for s in re.split(r"[\r\n]", out) if "|" in s and "%" in s]
    assert bars and all(s.lstrip("\x1b[A").strip().startswith("demo ") for s in bars), bars
    assert "section 1/2 'alpha' done in" in out and "section 2/2 'beta' done in" in out
