"""Results folders and study files are untrusted input (issue 20): hostile names never
leave the output folder, nothing that is not a regular file is replaced, a manifest
proves exactly what is in the folder, and nothing from a results or cache folder is
ever executed.

Every case checks the whole file-system diff of a temporary root: 0 files outside the
output folder, 0 tracebacks, ``verify-results`` incomplete for every alteration.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from pegvib_opt.cli import main as cli_main
from pegvib_opt.runs import _io

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from integrity_study import tiny_config, to_toml  # noqa: E402


def _snapshot(root: Path) -> dict[str, tuple]:
    """Every entry under ``root`` (not following links): kind, size, mtime, link target."""
    snap = {}
    for d, dirs, files in os.walk(root, followlinks=False):
        for n in dirs + files:
            p = Path(d) / n
            st = os.lstat(p)
            tgt = os.readlink(p) if stat.S_ISLNK(st.st_mode) else None
            snap[str(p.relative_to(root))] = (stat.S_IFMT(st.st_mode), st.st_size,
                                              st.st_mtime_ns, tgt)
    return snap


def _outside(before: dict, after: dict, allowed: str) -> list[str]:
    """Entries created or changed outside ``allowed`` (a relative folder of the root)."""
    changed = [k for k in set(before) | set(after) if before.get(k) != after.get(k)]
    return sorted(k for k in changed if k != allowed and not k.startswith(allowed + "/"))


HOSTILE_NAMES = ["/tmp/escaped", "../../x", "..", ".", "a/b", "a\\b", "", " ", "a b", "x\n",
                 "x\x00y", "é", "a" * 65, "javascript:alert(6)", "~", "$HOME", ".hidden",
                 "-" * 65, "CON:", "a*", "fig3_8\r", "x;rm -rf /"]


def _hostile_files(root: Path) -> list[tuple[str, str, str]]:
    """(study, toml text, name) for every hostile name in every named-table section."""
    names = HOSTILE_NAMES + [str(root / "escaped"), str(root / "sub" / ".." / "esc2")]
    out = []
    for n in names:
        q = json.dumps(n)
        out.append(("frequency-ratio", f'[maps.{q}]\nhalf_mm = 5.59\nk = [1.0, 1.1, 0.05]\n'
                                       f'theta_deg = [0.0, 10.0, 5.0]\n', n))
        out.append(("placement", f"[scenarios.{q}]\ndx_m = 0.0\n", n))
        out.append(("strategies", f'[limits.{q}]\nstop_delay_s = 0.1\n[bench]\nlimits = {q}\n'
                                  f'[paper]\nlimits = {q}\n', n))
    return out


_COMMAND = {"frequency-ratio": "study-frequency-ratio", "placement": "optimise-placement",
            "strategies": "study-strategies"}


def test_hostile_table_names_are_refused_by_check_config_and_the_run(tmp_path, monkeypatch,
                                                                     capsys):
    root = tmp_path / "root"
    (root / "sub").mkdir(parents=True)
    monkeypatch.chdir(root)
    before = _snapshot(root)
    cases = _hostile_files(root)
    n_refused = 0
    for i, (study, text, name) in enumerate(cases):
        cfg = tmp_path / f"c{i}.toml"
        cfg.write_text(text)
        for argv in (["check-config", str(cfg), "--study", study],
                     [_COMMAND[study], "--config", str(cfg), "--out", str(root / "out"),
                      "--no-progress"]):
            try:
                rc = cli_main(argv)
            except SystemExit as exc:  # argparse
                rc = exc.code
            err = capsys.readouterr().err
            assert rc == 2, (argv, name, err)
            assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
            n_refused += 1
            if name.strip() and "\x00" not in name and "\n" not in name and "\r" not in name:
                assert "must match [A-Za-z0-9_-]{1,64}" in err or "must name a" in err, err
    assert n_refused == 2 * len(cases) >= 120
    assert _outside(before, _snapshot(root), "out") == []
    assert not (root / "out").exists() or not any((root / "out").iterdir())


def test_the_name_rule_is_the_one_path_layer():
    assert _io.check_name("x", "fig3_8-A") == "fig3_8-A"
    for bad in HOSTILE_NAMES:
        with pytest.raises(ValueError, match=re.escape(_io.NAME_RULE)):
            _io.check_name("maps name", bad)
    for stem in ("../x", "/abs", ".hidden", "a/b", "", "x\x00", "a" * 200, "javascript:x"):
        with pytest.raises(ValueError):
            _io.output_path("out", stem, ".csv")
    with pytest.raises(ValueError):
        _io.output_path("", "x", ".csv")
    with pytest.raises(ValueError):
        _io.output_path("out", "x", "/../../y")


def test_empty_out_and_non_regular_targets_are_refused(tmp_path, monkeypatch, capsys):
    root = tmp_path / "root"
    root.mkdir()
    monkeypatch.chdir(root)
    fifo = root / "fifo"
    os.mkfifo(fifo)
    (root / "victim.csv").write_text("precious\n")
    (root / "results").mkdir()
    before = _snapshot(root)
    for argv in (["study-impact", "--out", ""], ["study-impact", "--out", str(fifo)],
                 ["report", "--results", str(root / "results"), "--out", ""],
                 ["report", "--results", str(root / "results"), "--out", str(fifo)],
                 ["report", "--results", str(root / "results"), "--out", str(root / "results")]):
        rc = cli_main(argv)
        err = capsys.readouterr().err
        assert rc == 2, (argv, err)
        assert "Traceback" not in err and err.count("\n") == 1, err
    assert _snapshot(root) == before
    if os.path.exists("/dev/full") and os.access("/dev/full", os.W_OK):
        st0 = os.lstat("/dev/full")
        assert cli_main(["report", "--results", str(root / "results"),
                         "--out", "/dev/full"]) == 2
        assert "not a regular file" in capsys.readouterr().err
        assert stat.S_ISCHR(os.lstat("/dev/full").st_mode) and os.lstat("/dev/full") == st0
    # a symbolic link where an output goes is never written through
    link = root / "results" / "report.html"
    link.symlink_to(root / "victim.csv")
    assert cli_main(["report", "--results", str(root / "results")]) == 2
    assert "symbolic link" in capsys.readouterr().err
    assert (root / "victim.csv").read_text() == "precious\n"


def test_writes_are_confined_to_the_output_folder(tmp_path):
    """A run confined to ``out``: a planted link in place of an output file, or of a
    bookkeeping folder pointing outside, is refused, never written through."""
    root = tmp_path
    out = root / "out"
    out.mkdir()
    outside = root / "outside"
    outside.mkdir()
    (outside / "victim.csv").write_text("precious\n")
    (out / ".tables").symlink_to(outside, target_is_directory=True)
    (out / "effective_config.toml").symlink_to(outside / "victim.csv")
    before = _snapshot(outside)
    _io.start_recording(out)
    try:
        with pytest.raises(ValueError, match="symbolic link"):
            _io.write_text(out / "effective_config.toml", "x")
        import pandas as pd

        from pegvib_opt._tables import write_csv

        with pytest.raises(ValueError, match="outside the output folder"):
            write_csv(pd.DataFrame({"a": [1]}), out, "t")
        with pytest.raises(ValueError, match="outside the output folder"):
            _io.write_text(out / ".." / "escaped.txt", "x")
    finally:
        _io.stop_recording()
    assert _snapshot(outside) == before
    assert not (root / "escaped.txt").exists()


def test_a_real_run_writes_nothing_outside_out_and_refuses_planted_links(tmp_path, capsys):
    """The tiny frequency-ratio study with odd but valid map names: every file it makes is
    under --out; a planted link in place of its effective_config.toml is refused."""
    from pegvib_opt.workflows.frequency_ratio import main

    root = tmp_path / "root"
    root.mkdir()
    cfg = tiny_config()
    cfg["maps"] = {"-x_Y-1": cfg["maps"]["fig3_8"]}
    cfg["optuna"].update({"ratios": [3.0], "n_trials": 4})
    cfg["ratio"]["enabled"] = False
    cfg["paths"]["enabled"] = False
    m = cfg["maps"]["-x_Y-1"]
    m["k"], m["theta_deg"] = [1.0, 1.2, 0.1], [0.0, 90.0, 45.0]
    path = tmp_path / "study.toml"
    path.write_text(to_toml(cfg))
    before = _snapshot(root)
    cwd = os.getcwd()
    os.chdir(root)
    try:
        # an Optuna storage the user names outside --out is theirs to choose: the study
        # uses it (and writes nothing else beside it)
        assert main(["--config", str(path), "--out", "out", "--no-progress",
                     "--storage", str(root / "shared.journal")]) == 0
    finally:
        os.chdir(cwd)
    after = _snapshot(root)
    assert set(_outside(before, after, "out")) <= {"shared.journal", "shared.journal.lock"}
    assert (root / "out" / "-x_Y-1_map.csv").is_file()
    assert _io.verify(root / "out") == []
    (root / "victim.toml").write_text("precious\n")
    (root / "out" / "effective_config.toml").unlink()
    (root / "out" / "effective_config.toml").symlink_to(root / "victim.toml")
    capsys.readouterr()
    assert main(["--config", str(path), "--out", str(root / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "symbolic link" in err and "Traceback" not in err
    assert (root / "victim.toml").read_text() == "precious\n"


# ----------------------------------------------------------------------- manifests
def _folder(tmp_path: Path) -> Path:
    out = tmp_path / "study"
    out.mkdir()
    (out / "a.csv").write_text("x\n1\n")
    (out / "b.png").write_bytes(b"\x89PNG\r\n\x1a\nfake")
    (out / "provenance.json").write_text(json.dumps({"study": "x", "code_version": "v"}))
    (out / "optuna.journal").write_text("{}\n")
    (out / ".cache").mkdir()
    (out / ".cache" / "entry.npz").write_bytes(b"cache")
    _io.write_manifest(out, files=[out / "a.csv", out / "b.png", out / "provenance.json"])
    return out


def _edit(out: Path, fn) -> None:
    man = json.loads((out / "manifest.json").read_text())
    man = fn(man)
    (out / "manifest.json").write_text(json.dumps(man) if not isinstance(man, str) else man)


def _deep(n: int) -> str:
    return '{"format": 1, "complete": true, "files": ' + "[" * n + "]" * n + "}"


ALTERATIONS = {
    "files empty": lambda out: _edit(out, lambda m: m | {"files": {}}),
    "entry dropped": lambda out: _edit(out, lambda m: m | {"files": {
        k: v for k, v in m["files"].items() if k != "a.csv"}}),
    "complete false": lambda out: _edit(out, lambda m: m | {"complete": False}),
    "complete missing": lambda out: _edit(out, lambda m: {k: v for k, v in m.items()
                                                          if k != "complete"}),
    "complete string": lambda out: _edit(out, lambda m: m | {"complete": "true"}),
    "csv added": lambda out: (out / "extra.csv").write_text("y\n"),
    "hidden-looking csv added": lambda out: (out / "javascript:alert(6).csv").write_text("y\n"),
    "folder added": lambda out: (out / "sub").mkdir(),
    "fifo added": lambda out: os.mkfifo(out / "pipe"),
    "listed file -> symlink to an outside copy": lambda out: (
        shutil.copy(out / "a.csv", out.parent / "copy.csv"), (out / "a.csv").unlink(),
        (out / "a.csv").symlink_to(out.parent / "copy.csv")),
    "unlisted symlink": lambda out: (out / "link.csv").symlink_to(out / "a.csv"),
    "entry leaving the folder": lambda out: _edit(out, lambda m: m | {"files": m["files"] | {
        "../../../etc/passwd": {"size": 1, "sha256": "0" * 64}}}),
    "absolute entry": lambda out: _edit(out, lambda m: m | {"files": m["files"] | {
        "/etc/passwd": {"size": 1, "sha256": "0" * 64}}}),
    "dotdot inside entry": lambda out: _edit(out, lambda m: m | {"files": {
        ("x/../" + k if k == "a.csv" else k): v for k, v in m["files"].items()}}),
    "string entry": lambda out: _edit(out, lambda m: m | {"files": m["files"] | {"a.csv": "x"}}),
    "files a list": lambda out: _edit(out, lambda m: m | {"files": list(m["files"])}),
    "files a string": lambda out: _edit(out, lambda m: m | {"files": "a.csv"}),
    "size a string": lambda out: _edit(out, lambda m: m | {"files": m["files"] | {
        "a.csv": m["files"]["a.csv"] | {"size": "4"}}}),
    "size huge": lambda out: _edit(out, lambda m: m | {"files": m["files"] | {
        "a.csv": m["files"]["a.csv"] | {"size": 10**400}}}),
    "sha wrong": lambda out: _edit(out, lambda m: m | {"files": m["files"] | {
        "a.csv": m["files"]["a.csv"] | {"sha256": "f" * 64}}}),
    "content changed": lambda out: (out / "a.csv").write_text("x\n2\n"),
    "listed file missing": lambda out: (out / "b.png").unlink(),
    "state file missing": lambda out: (out / "optuna.journal").unlink(),
    "state file a symlink": lambda out: ((out / "optuna.journal").unlink(),
                                         (out / "optuna.journal").symlink_to("/etc/hostname")),
    "manifest a list": lambda out: _edit(out, lambda m: "[1, 2]"),
    "manifest null": lambda out: _edit(out, lambda m: "null"),
    "manifest not json": lambda out: _edit(out, lambda m: "{not json"),
    "manifest binary": lambda out: (out / "manifest.json").write_bytes(b"\xff\xfe\x00"),
    "manifest deeply nested": lambda out: _edit(out, lambda m: _deep(200_000)),
    "manifest a symlink": lambda out: (
        shutil.copy(out / "manifest.json", out.parent / "m.json"),
        (out / "manifest.json").unlink(), (out / "manifest.json").symlink_to(out.parent / "m.json")),
    "manifest missing": lambda out: (out / "manifest.json").unlink(),
    "format 2": lambda out: _edit(out, lambda m: m | {"format": 2}),
    "state_files a string": lambda out: _edit(out, lambda m: m | {"state_files": "x"}),
    "state file leaving": lambda out: _edit(out, lambda m: m | {"state_files": [
        "optuna.journal", "../../etc/passwd"]}),
}


@pytest.fixture
def no_reads_outside(monkeypatch):
    """Record every path opened for reading; the test asserts none is outside a folder."""
    opened: list[str] = []
    real_open, real_os_open = open, os.open

    def rec_open(file, *a, **k):
        if isinstance(file, (str, os.PathLike)):
            opened.append(os.path.abspath(os.fspath(file)))
        return real_open(file, *a, **k)

    def rec_os_open(path, *a, **k):
        opened.append(os.path.abspath(os.fspath(path)))
        return real_os_open(path, *a, **k)

    import builtins
    import io

    monkeypatch.setattr(builtins, "open", rec_open)
    monkeypatch.setattr(io, "open", rec_open)
    monkeypatch.setattr(os, "open", rec_os_open)
    return opened


def test_untouched_folder_is_complete(tmp_path):
    assert _io.verify(_folder(tmp_path)) == []


@pytest.mark.parametrize("name", sorted(ALTERATIONS))
def test_every_alteration_makes_the_folder_incomplete(name, tmp_path, capsys, no_reads_outside):
    out = _folder(tmp_path)
    ALTERATIONS[name](out)
    no_reads_outside.clear()
    problems = _io.verify(out)
    assert problems, name
    assert all(isinstance(p, str) and "\n" not in p for p in problems)
    assert cli_main(["verify-results", str(out)]) == 1
    text = capsys.readouterr()
    assert "INCOMPLETE" in text.out and "Traceback" not in text.err + text.out
    inside = str(out.resolve()) + os.sep
    assert all(p.startswith(inside) or p == str(out.resolve()) for p in no_reads_outside), \
        [p for p in no_reads_outside if not p.startswith(inside)]


def test_hmac_signed_manifests(tmp_path, monkeypatch):
    monkeypatch.setenv(_io.HMAC_ENV, "secret-1")
    out = _folder(tmp_path)
    assert _io.verify(out) == []
    assert "hmac" in json.loads((out / "manifest.json").read_text())
    monkeypatch.setenv(_io.HMAC_ENV, "another key")
    assert any("hmac" in p for p in _io.verify(out))
    monkeypatch.setenv(_io.HMAC_ENV, "secret-1")
    # a consistent re-hash of an edited file is caught by the signature
    (out / "a.csv").write_text("x\n9\n")
    import hashlib

    _edit(out, lambda m: m | {"files": m["files"] | {"a.csv": {
        "size": 4, "sha256": hashlib.sha256(b"x\n9\n").hexdigest()}}})
    assert any("hmac" in p for p in _io.verify(out))
    # unsigned while the key is set
    _edit(out, lambda m: {k: v for k, v in m.items() if k != "hmac"})
    assert any("unsigned" in p for p in _io.verify(out))


# -------------------------------------------------------------------------- report
def _png(path: Path, colour: str) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    fig.subplots().plot([0, 1], color=colour)
    fig.savefig(path, format="png")


def _study_folder(root: Path, name: str = "frequency_ratio") -> Path:
    out = root / name
    out.mkdir(parents=True)
    (out / "reproduction.csv").write_text("claim,paper,ours,verdict\nx,1,1,reproduced\n")
    _png(out / "fig3_10.png", "blue")
    (out / "provenance.json").write_text(json.dumps({"study": name, "git_commit": "abc",
                                                     "package_version": "0.1.0"}))
    _io.write_manifest(out, files=[p for p in out.iterdir()])
    return out


@pytest.mark.parametrize("attack", ["figure symlink", "javascript csv", "outside csv symlink",
                                    "manifest lists outside", "study folder symlink"])
def test_the_report_never_follows_links_or_embeds_outside_files(attack, tmp_path):
    import base64

    from pegvib_opt.runs.report import collect, render_html

    root = tmp_path / "results"
    secret = tmp_path / "secret.png"
    _png(secret, "red")
    secret_b64 = base64.b64encode(secret.read_bytes()).decode()
    if attack == "study folder symlink":
        other = _study_folder(tmp_path / "elsewhere")
        root.mkdir()
        (root / "frequency_ratio").symlink_to(other, target_is_directory=True)
    else:
        out = _study_folder(root)
        if attack == "figure symlink":
            (out / "fig3_10.png").unlink()
            (out / "fig3_10.png").symlink_to(secret)
        elif attack == "javascript csv":
            (out / "javascript:alert(6).csv").write_text("a\n1\n")
        elif attack == "outside csv symlink":
            (out / "data.csv").symlink_to(tmp_path / "secret.png")
        else:
            import hashlib

            _edit(out, lambda m: m | {"files": m["files"] | {"../secret.png": {
                "size": secret.stat().st_size,
                "sha256": hashlib.sha256(secret.read_bytes()).hexdigest()}}})
    rep = collect(root, current_commit="abc", current_version="0.1.0")
    fr = next(s for s in rep.studies if s.info.folder == "frequency_ratio")
    assert fr.status == "incomplete", fr
    page = render_html(rep)
    assert secret_b64 not in page
    for href in re.findall(r'href="([^"]*)"', page):
        assert href.startswith("#") or not re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:", href), href


def test_report_links_are_relative_and_encoded(tmp_path):
    from pegvib_opt.runs.report import collect, render_html

    root = tmp_path / "results"
    _study_folder(root)
    rep = collect(root, current_commit="abc", current_version="0.1.0")
    fr = next(s for s in rep.studies if s.info.folder == "frequency_ratio")
    assert fr.status == "ok", fr.problems
    page = render_html(rep)
    hrefs = [h for h in re.findall(r'href="([^"]*)"', page) if not h.startswith("#")]
    assert hrefs and all((root / h).is_file() for h in hrefs)


# ------------------------------------------------------------------ no code from data
_FORBIDDEN = [r"pickle\.loads?\(", r"joblib\.load\(", r"read_pickle\(", r"\bMemory\(",
              r"cloudpickle\.loads?\(", r"dill\.loads?\(", r"allow_pickle\s*=\s*True",
              r"shelve\.open\(", r"marshal\.loads?\("]
# the one pickle read in the package: the Optuna background process reads its job from
# the pipe its parent process wrote (never a file, never a results or cache folder)
_ALLOWED = {("pegvib_opt/search/optuna_background.py", "pickle.loads(sys.stdin.buffer.read())"),
            ("pegvib_opt/runs/optuna_background.py", "pickle.loads(sys.stdin.buffer.read())")}


def test_no_pickle_or_joblib_load_anywhere_in_the_package():
    hits = []
    for p in sorted((ROOT / "pegvib_opt").rglob("*.py")):
        rel = p.relative_to(ROOT).as_posix()
        for i, line in enumerate(p.read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            for pat in _FORBIDDEN:
                if re.search(pat, code) and not any(rel == a and s in code for a, s in _ALLOWED):
                    hits.append(f"{rel}:{i}: {line.strip()}")
            if re.search(r"np\.load\(", code) and "allow_pickle=False" not in code:
                hits.append(f"{rel}:{i}: np.load without allow_pickle=False")
    assert hits == []


def _boom(x):
    return {"value": x * 2, "arr": __import__("numpy").arange(3) * x}


class _Evil:
    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_planted_pickles_in_the_cache_are_never_executed(tmp_path):
    import pickle

    import numpy as np

    from pegvib_opt.runs import parallel

    cache = tmp_path / "cache"
    marker = tmp_path / "PWNED"
    args = [(1,), (2,), (3,)]
    first = parallel.run_chunks(_boom, args, cache_dir=cache)
    entries = sorted((cache / "chunks").rglob("*.npz"))
    assert len(entries) == 3
    payload = pickle.dumps(_Evil(str(marker)))
    for e in entries:  # replace every entry (and plant the old .pkl names) with a pickle
        e.write_bytes(payload)
        e.with_suffix(".pkl").write_bytes(payload)
        e.with_suffix(".npy").write_bytes(payload)
    # an .npz whose arrays are object arrays (pickled inside the zip)
    with open(entries[0], "wb") as fh:
        np.savez(fh, meta=np.array([_Evil(str(marker))], dtype=object))
    again = parallel.run_chunks(_boom, args, cache_dir=cache)
    assert not marker.exists()
    for a, b in zip(first, again, strict=True):
        assert a["value"] == b["value"] and np.array_equal(a["arr"], b["arr"])
    # the same through the memoising cache used by the co-design and frequency studies
    dc = parallel.DataCache(tmp_path / "dc").cache(_boom)
    assert dc(4)["value"] == 8
    for e in (tmp_path / "dc").rglob("*.npz"):
        e.write_bytes(payload)
    assert dc(4)["value"] == 8 and not marker.exists()


def test_an_entry_renamed_or_altered_is_recomputed(tmp_path):
    import numpy as np

    from pegvib_opt.runs import parallel

    p = tmp_path / "e.npz"
    assert parallel.store_value(p, "k1", {"a": np.arange(4.0)})
    ok, v = parallel.load_value(p, "k1")
    assert ok and np.array_equal(v["a"], np.arange(4.0))
    assert parallel.load_value(p, "k2") == (False, None)  # stored under another key
    data = bytearray(p.read_bytes())
    i = data.find(np.arange(4.0).tobytes())
    assert i > 0
    data[i] ^= 1
    p.write_bytes(bytes(data))
    assert parallel.load_value(p, "k1") == (False, None)  # content altered


def test_subprocess_verify_results_never_tracebacks(tmp_path):
    out = _folder(tmp_path)
    _edit(out, lambda m: _deep(500_000))
    r = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "verify-results", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "Traceback" not in r.stderr and "INCOMPLETE" in r.stdout
