"""Re-runnable input fuzzer (issue 9): tries bad values at every entry point and prints

    entry point | values tried | clean errors | tracebacks | hangs | wrong successes

for the CLI, the study files, the output folder and the public Python API, then the
failures themselves. A "clean error" is exit status 2 (or a ParameterError /
ModelError) with one line naming the parameter; a "hang" is more than ``--timeout``
seconds (SIGALRM); a "wrong success" is a bad value accepted.

    python studies/fuzz_inputs.py [--timeout 10] [--quick]

Deterministic (the bad values are listed, not drawn); runs in-process.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pegvib_opt.errors import ModelError, ParameterError  # noqa: E402
from tests._fuzz_cases import (  # noqa: E402
    bad_cli_texts,
    cli_options,
    iter_bad_study_cases,
    run_cli,
)


class _Hang(Exception):
    pass


def _alarm(_sig, _frame):
    raise _Hang


class Tally:
    def __init__(self):
        self.rows = defaultdict(lambda: {"tried": 0, "clean": 0, "traceback": 0, "hang": 0,
                                         "wrong": 0})
        self.failures: list[tuple[str, str, str]] = []

    def add(self, entry: str, what: str, verdict: str, detail: str = "") -> None:
        r = self.rows[entry]
        r["tried"] += 1
        r[verdict] += 1
        if verdict != "clean":
            self.failures.append((entry, verdict, f"{what}: {detail}"[:300]))


def _timed(fn, timeout: float):
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        return fn()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


def _cli_case(t: Tally, entry: str, argv: list[str], timeout: float, needle: str = "") -> None:
    try:
        r = _timed(lambda: run_cli(argv), timeout)
    except _Hang:
        t.add(entry, " ".join(argv), "hang", f"> {timeout} s")
        return
    if r.traceback:
        t.add(entry, " ".join(argv), "traceback", r.traceback.strip().splitlines()[-1])
    elif r.code == 0:
        t.add(entry, " ".join(argv), "wrong", "exit 0")
    elif r.clean_error and needle in r.stderr:
        t.add(entry, " ".join(argv), "clean")
    else:
        t.add(entry, " ".join(argv), "traceback" if "Traceback" in r.stderr else "wrong",
              f"exit {r.code}: {r.stderr.strip()[:200]}")


def fuzz_cli(t: Tally, timeout: float) -> None:
    for o in cli_options():
        for text in bad_cli_texts(o):
            _cli_case(t, "CLI", [o.command, f"{o.option}={text}"], timeout, o.option)
        _cli_case(t, "CLI", [o.command, o.option, "1", o.option, "1"], timeout, o.option)
    for argv in (["sweep-time", "--uncertainty-mm", "1e6"], ["sweep-time", "--uncertainty-mm", "900"],
                 ["sweep-time", "--omega-rad-s", "1e308"], ["engage", "--sample-rate-hz", "1e6"],
                 ["engage", "--sample-rate-hz", "1000", "--t-max-s", "600"],
                 ["engage", "--seed", "-1"], ["engage", "--seed", "4294967296"],
                 ["impact", "--set", "m3_kg=8", "--set", "m3_kg=9"],
                 ["impact", "--set", "m3_kg=-8"], ["impact", "--set", "m3_kg=nan"],
                 ["impact", "--set", "zz=1"], ["impact", "--theta2-deg", "0"],
                 ["impact", "--set", "m3_kg=1e308"], ["impact", "--set", "a1_m=1e308"],
                 ["impact", "--set", "a2_m=inf"], ["impact", "--set", "m3_kg"],
                 ["impact", "--set", "I1_kgm2=-1"], ["impact", "--set", "r3_m=x"],
                 ["impact", "--speed-m-s", "0"], ["impact", "--mu", "3"],
                 ["study-impact", "--set", "robot.m3_kg=8", "--set", "robot.m3_kg=9"],
                 ["study-engagement", "--set", "run.seed=-1"],
                 ["study-frequency-ratio", "--set", "sweep.omega_rad_s=abc"],
                 ["check-config", "/nonexistent.toml"], ["check-config", "/tmp"],
                 ["init-config", "nope"], ["init-config", "impact", "/proc/x.toml"],
                 ["init-config", "impact", "/nonexistent/x.toml"],
                 ["report", "--results", "/nonexistent"], ["report", "--out", "/proc/x.html"],
                 ["report", "--out", "/sys/x.html"]):
        _cli_case(t, "CLI", argv, timeout)


_STUDY_COMMANDS = {"frequency_ratio": "study-frequency-ratio", "impact": "study-impact",
                   "placement": "optimise-placement", "engagement": "study-engagement"}


def _toml_text(v) -> str:
    import tomli_w

    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return tomli_w.dumps({"v": v}).split("=", 1)[1].strip()


def fuzz_study_set(t: Tally, timeout: float, quick: bool) -> None:
    """Every study command with ``--set key=<bad value>`` (counted with the CLI)."""
    from pegvib_opt.schemas import STUDIES

    with tempfile.TemporaryDirectory() as d:
        for study in STUDIES:
            for i, (leaf, value) in enumerate(iter_bad_study_cases(study)):
                if isinstance(value, dict) or (quick and i % 4):
                    continue
                out = str(Path(d) / f"out{study}{i}")  # fresh per case
                cmd = _STUDY_COMMANDS.get(study, f"study-{study.replace('_', '-')}")
                _cli_case(t, "CLI", [cmd, "--out", out, "--no-progress",
                                     "--set", f"{leaf.key}={_toml_text(value)}"], timeout,
                          leaf.path[-1])
                if Path(out).exists():
                    t.add("CLI", f"{study} --set {leaf.key}", "wrong", "output folder written")


def fuzz_study_files(t: Tally, timeout: float, quick: bool) -> None:
    from pegvib_opt.schemas import STUDIES, load_study_config

    for study in STUDIES:
        for i, (leaf, value) in enumerate(iter_bad_study_cases(study)):
            if quick and i % 4:
                continue
            from tests._fuzz_cases import with_value

            cfg = with_value(study, leaf, value)
            what = f"{study}: {leaf.key} = {value!r}"
            try:
                _timed(lambda cfg=cfg, study=study: load_study_config(study, cfg,
                                                                        source="f.toml"),
                       timeout)
            except ParameterError as exc:
                ok = "\n" not in str(exc) and leaf.path[-1] in str(exc)
                t.add("study files", what, "clean" if ok else "wrong", str(exc))
            except _Hang:
                t.add("study files", what, "hang")
            except Exception:  # noqa: BLE001
                t.add("study files", what, "traceback", traceback.format_exc().splitlines()[-1])
            else:
                t.add("study files", what, "wrong", "accepted")
    # whole files that are not study files
    with tempfile.TemporaryDirectory() as d:
        for name, content in (("garbage.toml", b"[[[ not toml"), ("binary.toml", b"\xff\xfe\x00"),
                              ("list.toml", b"sweep = [1, 2]"), ("dir.toml", None)):
            p = Path(d) / name
            if content is None:
                p.mkdir()
            else:
                p.write_bytes(content)
            _cli_case(t, "study files", ["check-config", str(p), "--study", "frequency-ratio"],
                      timeout)


def fuzz_names(t: Tally, timeout: float) -> None:
    """Hostile table names (paths, separators, control characters...) in every named-table
    section, through check-config and the study command: each must be refused, and no
    file may appear outside the output folder (issue 20)."""
    from tests.test_integrity_hostile import _COMMAND, _hostile_files, _outside, _snapshot

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "root"
        (root / "sub").mkdir(parents=True)
        before = _snapshot(root)
        cwd = os.getcwd()
        os.chdir(root)
        try:
            for i, (study, text, _name) in enumerate(_hostile_files(root)):
                cfg = Path(tmp) / f"n{i}.toml"
                cfg.write_text(text)
                _cli_case(t, "study-file names", ["check-config", str(cfg), "--study", study],
                          timeout)
                _cli_case(t, "study-file names", [_COMMAND[study], "--config", str(cfg),
                                                  "--out", str(root / "out"), "--no-progress"],
                          timeout)
        finally:
            os.chdir(cwd)
        for path in _outside(before, _snapshot(root), "out"):
            t.add("study-file names", path, "wrong", "a file outside the output folder")


def _ro_mount() -> Path | None:
    """A read-only tmpfs when this machine allows mounting (root in a container often does)."""
    d = Path(tempfile.mkdtemp(prefix="fuzz-ro-"))
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "none", str(d)],
                       capture_output=True)
    return d if r.returncode == 0 else None


def fuzz_output_folder(t: Tally, timeout: float) -> None:
    ro = _ro_mount()
    try:
        with tempfile.TemporaryDirectory() as d:
            f = Path(d) / "a_file"
            f.write_text("x")
            faults = [str(f), str(f / "out"), "/proc/fuzz_out", "/sys/fuzz_out"]
            if ro is not None:
                faults.append(str(ro / "out"))
            from pegvib_opt.schemas import STUDIES

            for cmd in sorted({_STUDY_COMMANDS.get(s, f"study-{s.replace('_', '-')}")
                               for s in STUDIES}):
                for out in faults:
                    _cli_case(t, "output folder", [cmd, "--out", out, "--no-progress"], timeout,
                              "output folder")
    finally:
        if ro is not None:
            subprocess.run(["umount", str(ro)], capture_output=True)
            os.rmdir(ro)


def _api_cases():
    """(name, thunk) pairs of public calls with one bad argument each."""
    from pegvib_opt.engagement.bench import BenchParams
    from pegvib_opt.engagement.strategy import StrategyParams
    from pegvib_opt.geometry import Chamfer, PegHole, ToleranceBox, Uncertainty
    from pegvib_opt.paths.trajectories import LissajousPath
    from pegvib_opt.search.coverage import coverage_time, engagement_time_stats
    from pegvib_opt.search.sweep import paper_sweep_time
    from pegvib_opt.search.vibration import amplitudes, frequency_limits

    nan, inf = math.nan, math.inf
    tol = PegHole().tolerance_box()
    unc = Uncertainty.symmetric_mm(5.59)
    amp = amplitudes(unc, tol)
    path = LissajousPath(amp.a_m, amp.b_m, 4.0, 1.1, 0.0)
    bad_pos = [nan, inf, -inf, 0.0, -1.0, "4", None, True]
    cases = []
    for v in bad_pos:
        cases += [
            (f"PegHole.from_mm(hole_radius_mm={v!r})", lambda v=v: PegHole.from_mm(hole_radius_mm=v)),
            (f"ToleranceBox.from_mm({v!r})", lambda v=v: ToleranceBox.from_mm(v)),
            (f"Uncertainty.symmetric_mm({v!r})", lambda v=v: Uncertainty.symmetric_mm(v)),
            (f"amplitudes(safety_factor={v!r})", lambda v=v: amplitudes(unc, tol, safety_factor=v)),
            (f"frequency_limits(delay_s={v!r})", lambda v=v: frequency_limits(
                a_m=amp.a_m, b_m=amp.b_m, k=1.1, delay_s=v, insertion_speed_m_s=0.05,
                chamfer=Chamfer.from_angle(0.78))),
            (f"frequency_limits(k={v!r})", lambda v=v: frequency_limits(
                a_m=amp.a_m, b_m=amp.b_m, k=v, delay_s=0.19, insertion_speed_m_s=0.05,
                chamfer=Chamfer.from_angle(0.78))),
            (f"LissajousPath(omega_rad_s={v!r})", lambda v=v: LissajousPath(amp.a_m, amp.b_m, v, 1.1)),
            (f"LissajousPath(k={v!r})", lambda v=v: LissajousPath(amp.a_m, amp.b_m, 4.0, v)),
            (f"paper_sweep_time(t_max_s={v!r})", lambda v=v: paper_sweep_time(path, tol, t_max_s=v)),
            (f"coverage_time(t_max_s={v!r})", lambda v=v: coverage_time(path, tol, unc, t_max_s=v)),
            (f"coverage_time(resolution_m={v!r})", lambda v=v: coverage_time(
                path, tol, unc, resolution_m=v)) if v is not None else None,
            (f"engagement_time_stats(t_max_s={v!r})", lambda v=v: engagement_time_stats(
                path, tol, unc, t_max_s=v)),
            (f"BenchParams(sample_rate_hz={v!r})", lambda v=v: BenchParams(sample_rate_hz=v)),
            # 0 s is a valid (ideal) stop delay for the bench: not a bad value there
            (f"BenchParams(stop_delay_s={v!r})", lambda v=v: BenchParams(stop_delay_s=v))
            if v != 0.0 else None,
            (f"StrategyParams(h_t_m={v!r})", lambda v=v: StrategyParams(h_t_m=v)),
        ]
    for v in (nan, inf, -0.5, 1.5, "0.5", True):
        cases += [
            (f"coverage_time(target_fraction={v!r})", lambda v=v: coverage_time(
                path, tol, unc, target_fraction=v)),
            (f"StrategyParams(safety_factor={v!r})", lambda v=v: StrategyParams(safety_factor=v)),
            (f"BenchParams(friction_coefficient={-1 if v == 1.5 else v!r})",
             lambda v=v: BenchParams(friction_coefficient=-1.0 if v == 1.5 else v)),
        ]
    # work over any reasonable budget must be refused, not run
    cases += [
        ("paper_sweep_time(t_max_s=1e308)", lambda: paper_sweep_time(path, tol, t_max_s=1e308)),
        ("coverage_time(resolution_m=1e-9)", lambda: coverage_time(path, tol, unc, resolution_m=1e-9)),
        ("coverage_time(U=1000 m)", lambda: coverage_time(
            path, tol, Uncertainty.symmetric_mm(1e6))),
        ("LissajousPath(omega_rad_s=1e308) sweep", lambda: paper_sweep_time(
            LissajousPath(amp.a_m, amp.b_m, 1e308, 1.1), tol)),
    ]
    return [c for c in cases if c is not None]


def fuzz_api(t: Tally, timeout: float) -> None:
    for name, thunk in _api_cases():
        try:
            _timed(thunk, timeout)
        except (ParameterError, ModelError) as exc:
            t.add("Python API", name, "clean" if "\n" not in str(exc) else "wrong", str(exc))
        except _Hang:
            t.add("Python API", name, "hang", f"> {timeout} s")
        except Exception:  # noqa: BLE001
            t.add("Python API", name, "traceback", traceback.format_exc().strip().splitlines()[-1])
        else:
            t.add("Python API", name, "wrong", "accepted")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds before a case is a hang")
    ap.add_argument("--quick", action="store_true", help="a quarter of the study-file cases")
    ap.add_argument("--show", type=int, default=40, help="failures to list")
    args = ap.parse_args(argv)
    t = Tally()
    t0 = time.perf_counter()
    fuzz_cli(t, args.timeout)
    fuzz_study_set(t, args.timeout, args.quick)
    fuzz_study_files(t, args.timeout, args.quick)
    fuzz_output_folder(t, args.timeout)
    fuzz_names(t, args.timeout)
    fuzz_api(t, args.timeout)
    from tabulate import tabulate

    rows = [[e, r["tried"], r["clean"], r["traceback"], r["hang"], r["wrong"]]
            for e, r in t.rows.items()]
    print(tabulate(rows, headers=["entry point", "values tried", "clean errors", "tracebacks",
                                  "hangs", "wrong successes"], tablefmt="github"))
    print(f"\n{sum(r[1] for r in rows)} values in {time.perf_counter() - t0:.0f} s")
    if t.failures:
        print(f"\nfailures ({len(t.failures)}; first {args.show}):")
        for e, v, d in t.failures[: args.show]:
            print(f"  [{e}] {v}: {d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
