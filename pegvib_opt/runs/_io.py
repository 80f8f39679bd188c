"""Atomic output files, the record of what a run wrote, and ``manifest.json`` (private).

Every output is written to a hidden temporary file in its own folder and moved
into place with :func:`os.replace`, so a kill at any moment leaves either the old
file or the new one under a file name, never a partial one. A study writes
``manifest.json`` last (:func:`write_manifest`): every file the run wrote with its
size and SHA-256, plus the provenance. A folder without a manifest, or whose files
differ from it (:func:`verify`), is an incomplete run.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from .._validate import NAME_RULE, check_name  # the one name rule (re-exported)
from ..errors import ParameterError
from .output_dir import check_output_dir  # re-exported: its home before issue 18

__all__ = ["NAME_RULE", "check_name", "output_path", "check_writable_target", "atomic_write",
           "record", "start_recording", "stop_recording", "recorded", "sha256", "write_manifest",
           "verify", "verified_files", "read_manifest", "HMAC_ENV", "extras", "remove_temporaries",
           "fingerprint", "unchanged", "unrecord", "write_text", "MANIFEST", "STATE_SUFFIXES",
           "check_output_dir"]

MANIFEST = "manifest.json"
#: files that hold resumable state rather than results (listed, not checksummed)
STATE_SUFFIXES = (".journal", ".db", ".sqlite", ".sqlite3")
_TMP_SUFFIX = ".partial"

_umask = os.umask(0)
os.umask(_umask)
_recorded: dict[str, Path] | None = None
_root: Path | None = None  # every write of the current run must land under it

_STEM = re.compile(r"\A[A-Za-z0-9_-][A-Za-z0-9_.-]{0,159}\Z")
_SUFFIX = re.compile(r"\A(\.[A-Za-z0-9]{1,12})*\Z")


def _short(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 70 else r[:67] + "..."


def output_path(out_dir: str | Path, stem: str, suffix: str = "") -> Path:
    """The one way an output file name is made: ``<out_dir>/<stem><suffix>``, with
    ``stem`` a single file-name component (letters, digits, ``_ - .``, not starting
    with a dot, no ``..``, at most 160 characters) and ``suffix`` like ``.csv``.
    Anything else is a ParameterError: no name can leave ``out_dir``."""
    if str(out_dir) == "":
        raise ParameterError("output folder must not be empty (got '')")
    if not isinstance(stem, str) or not _STEM.match(stem) or ".." in stem:
        raise ParameterError(f"output file name must be one name of letters, digits, '_', "
                             f"'-' and '.' (no '..', not starting with '.'; got {_short(stem)})")
    if not isinstance(suffix, str) or not _SUFFIX.match(suffix):
        raise ParameterError(f"output file suffix must be like '.csv' (got {_short(suffix)})")
    return Path(out_dir) / f"{stem}{suffix}"


def check_writable_target(path: str | Path) -> Path:
    """Refuse to write ``path`` when something other than a regular file is there (a
    device, folder, FIFO, socket or symbolic link is never replaced), or when a run is
    recording and ``path`` would land outside its output folder."""
    path = Path(path)
    if str(path) in ("", "."):
        raise ParameterError("output file name must not be empty")
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise ParameterError(f"output file {str(path)!r} cannot be checked ({exc.strerror})"
                             ) from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        kind = ("a symbolic link" if stat.S_ISLNK(st.st_mode) else
                "a folder" if stat.S_ISDIR(st.st_mode) else "a device, FIFO or socket")
        raise ParameterError(f"output file {str(path)!r} is {kind}, not a regular file; "
                             f"it is never replaced (remove it or choose another output)")
    if _root is not None:
        try:
            path.parent.resolve().relative_to(_root)
        except ValueError:
            raise ParameterError(f"output file {str(path)!r} would be written outside the "
                                 f"output folder {str(_root)!r}; refused") from None
    return path
_sha_cache: dict[tuple[str, int, int, int, int], str] = {}


def atomic_write(path: str | Path, write: Callable[[Path], Any]) -> Path:
    """Call ``write(tmp)`` on a hidden temporary path beside ``path``, then move it to
    ``path`` in one step (readers see the old file or the complete new one)."""
    path = check_writable_target(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=_TMP_SUFFIX, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    record(path)
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Atomically write ``text`` (UTF-8) to ``path``."""
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def start_recording(root: str | Path | None = None) -> None:
    """Start a fresh record of the files written by this process (one per study run);
    with ``root`` (the output folder) every write until :func:`stop_recording` must land
    inside it (:func:`check_writable_target`)."""
    global _recorded, _root
    _recorded = {}
    _root = Path(root).resolve() if root is not None else None


def stop_recording() -> None:
    """End the confinement of writes set by :func:`start_recording` (the record stays)."""
    global _root
    _root = None


def record(path: str | Path) -> None:
    """Note ``path`` as an output of the current run (a no-op when not recording)."""
    if _recorded is not None:
        p = Path(path).resolve()
        _recorded[str(p)] = p


def unrecord(path: str | Path) -> None:
    """Drop ``path`` from the record (for bookkeeping files that are not outputs)."""
    if _recorded is not None:
        _recorded.pop(str(Path(path).resolve()), None)


def recorded() -> list[Path]:
    """The files written (or confirmed up to date) since :func:`start_recording`."""
    return sorted(_recorded.values()) if _recorded is not None else []


def sha256(path: str | Path) -> str:
    """SHA-256 of a file (memoised on its path and :func:`fingerprint`)."""
    p = Path(path)
    st = p.stat()
    k = (str(p.resolve()), st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino)
    got = _sha_cache.get(k)
    if got is None:
        h = hashlib.sha256()
        with p.open("rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        got = _sha_cache[k] = h.hexdigest()
    return got


def fingerprint(path: str | Path) -> list[int]:
    """Size, modification and change times (ns) and inode of a file: any write to it,
    rename onto it or copy of it changes one of them (the kernel sets the change time
    on every write; it cannot be set back)."""
    st = os.stat(path)
    return [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino]


def unchanged(path: str | Path, sha: str | None, fp: list[int] | None = None) -> bool:
    """Whether ``path`` still holds the content whose SHA-256 is ``sha``: known without
    reading it when its :func:`fingerprint` is ``fp`` (recorded right after it was
    written), else by hashing it. A warm rerun checks its tables and figures this way;
    :func:`verify` always hashes."""
    p = Path(path)
    try:
        st = p.stat()
    except OSError:
        return False
    if sha is None:
        return False
    if fp is not None and [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino] == list(fp):
        _sha_cache[(str(p.resolve()), *fp)] = sha  # for the manifest
        return True
    return sha256(p) == sha


def remove_temporaries(out_dir: str | Path) -> int:
    """Delete temporary files left in ``out_dir`` by a killed run; return how many."""
    n = 0
    for p in Path(out_dir).glob(f".*{_TMP_SUFFIX}"):
        try:
            p.unlink()
            n += 1
        except OSError:
            pass
    return n


def _entries(out: Path, files: Iterable[Path]) -> tuple[dict, list[str]]:
    outputs: dict[str, dict[str, Any]] = {}
    state: list[str] = []
    for p in files:
        try:
            rel = p.resolve().relative_to(out.resolve()).as_posix()
        except ValueError:
            continue
        if rel == MANIFEST or not p.is_file() or p.is_symlink():
            continue
        if p.suffix in STATE_SUFFIXES:
            state.append(rel)
        else:
            outputs[rel] = {"size": p.stat().st_size, "sha256": sha256(p)}
    state += [p.name for p in out.iterdir() if p.suffix in STATE_SUFFIXES and p.name not in state
              and not p.name.startswith(".") and p.is_file() and not p.is_symlink()]
    return dict(sorted(outputs.items())), sorted(state)


HMAC_ENV = "PEGVIB_OPT_MANIFEST_KEY"
"""Environment variable holding a secret key: when set, :func:`write_manifest` signs the
manifest (HMAC-SHA256, field ``hmac``) and :func:`verify` requires a valid signature."""
MAX_MANIFEST_BYTES = 64 << 20


def _signature(doc: dict[str, Any], key: str) -> str:
    import hmac

    body = {k: v for k, v in doc.items() if k != "hmac"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hmac.new(key.encode(), text.encode(), hashlib.sha256).hexdigest()


def write_manifest(out_dir: str | Path, *, files: Iterable[Path] | None = None,
                   extra: dict[str, Any] | None = None) -> Path:
    """Write ``manifest.json`` into ``out_dir``: ``files`` (default: every file recorded
    since :func:`start_recording`) with size and SHA-256, state files by name, and the
    contents of ``provenance.json``; signed when :data:`HMAC_ENV` is set."""
    out = Path(out_dir)
    outputs, state = _entries(out, recorded() if files is None else files)
    prov_path = out / "provenance.json"
    try:
        prov = json.loads(prov_path.read_text()) if prov_path.is_file() else {}
    except ValueError:
        prov = {}
    from .identity import code_version

    doc = {"format": 1, "complete": True, "code_version": code_version(), **(extra or {}),
           "files": outputs, "state_files": state, "provenance": prov}
    key = os.environ.get(HMAC_ENV)
    if key:
        doc["hmac"] = _signature(doc, key)
    return write_text(out / MANIFEST, json.dumps(doc, indent=2, sort_keys=False) + "\n")


def _hidden(rel: str) -> bool:
    return any(part.startswith(".") for part in rel.split("/"))


def _present(out: Path) -> tuple[dict[str, str], list[str]]:
    """Every visible entry under ``out`` (hidden files and folders hold caches and
    bookkeeping) by relative path -> kind, walking without following any symbolic link."""
    found: dict[str, str] = {}
    problems: list[str] = []
    stack = [("", out)]
    n = 0
    while stack:
        rel0, d = stack.pop()
        try:
            entries = sorted(os.scandir(d), key=lambda e: e.name)
        except OSError as exc:
            problems.append(f"{rel0 or '.'}: folder cannot be listed ({exc.strerror})")
            continue
        for e in entries:
            rel = f"{rel0}{e.name}"
            if e.name.startswith(".") or rel == MANIFEST:
                continue
            n += 1
            if n > 100_000:
                problems.append("more than 100000 entries: not a study output folder")
                return found, problems
            if e.is_symlink():
                found[rel] = "symlink"
            elif e.is_dir(follow_symlinks=False):
                found[rel] = "folder"
                if rel.count("/") < 8:
                    stack.append((rel + "/", Path(e.path)))
            elif e.is_file(follow_symlinks=False):
                if e.name.endswith(".lock"):  # a lock of a storage in use (no content)
                    continue
                found[rel] = "file"
            else:
                found[rel] = "special"
    return found, problems


def _safe_rel(name: Any) -> bool:
    """A manifest entry: a relative POSIX path of plain names (no '..', no leading '/')."""
    if not isinstance(name, str) or not name or len(name) > 1000 or name.startswith("/"):
        return False
    return all(_STEM.match(part) and ".." not in part for part in name.split("/"))


def _regular(out: Path, rel: str) -> os.stat_result | None:
    """lstat of ``out/rel`` when it and every folder on the way are real (not symbolic
    links) and it is a regular file; else None."""
    p = out
    parts = rel.split("/")
    for i, part in enumerate(parts):
        p = p / part
        try:
            st = os.lstat(p)
        except OSError:
            return None
        want = stat.S_ISREG if i == len(parts) - 1 else stat.S_ISDIR
        if not want(st.st_mode):
            return None
    return st


def _hash_nofollow(path: Path) -> str:
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    h = hashlib.sha256()
    with os.fdopen(fd, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_manifest(out_dir: str | Path) -> tuple[dict[str, Any] | None, list[str]]:
    """The manifest of ``out_dir`` (a dict) and the problems found reading it; never
    follows a symbolic link, never raises."""
    mpath = Path(out_dir) / MANIFEST
    try:
        st = os.lstat(mpath)
    except OSError:
        return None, [f"no {MANIFEST}: the run did not finish (or is still running)"]
    if not stat.S_ISREG(st.st_mode):
        return None, [f"{MANIFEST} is not a regular file (a symbolic link or other entry)"]
    if st.st_size > MAX_MANIFEST_BYTES:
        return None, [f"{MANIFEST} is larger than {MAX_MANIFEST_BYTES >> 20} MiB"]
    try:
        fd = os.open(mpath, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        with os.fdopen(fd, "rb") as fh:
            man = json.loads(fh.read().decode("utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        what = exc.strerror if isinstance(exc, OSError) else type(exc).__name__
        return None, [f"{MANIFEST} is unreadable ({what})"]
    if not isinstance(man, dict):
        return None, [f"{MANIFEST} is not a JSON object"]
    return man, []


def verify(out_dir: str | Path) -> list[str]:
    """Problems that make ``out_dir`` an incomplete run (empty list: complete).

    Complete means: ``manifest.json`` is a regular file with ``"complete": true`` and
    well-formed entries; the visible files of the folder are exactly the listed ones
    (outputs with their size and SHA-256, state files by name); nothing listed or
    present is a symbolic link, a folder where a file should be, or a path leaving the
    folder; and, when :data:`HMAC_ENV` is set, the signature is valid. Nothing outside
    the folder is read and no symbolic link is followed."""
    out = Path(out_dir)
    try:
        if not out.is_dir():
            return [f"{out}: not a folder"]
    except OSError as exc:
        return [f"{out}: cannot be read ({exc.strerror})"]
    man, bad = read_manifest(out)
    if man is None:
        return bad
    if man.get("format") != 1:
        bad.append(f"format must be 1 (got {_short(man.get('format'))})")
    if man.get("complete") is not True:
        bad.append(f"complete is {_short(man.get('complete'))}, not true: the run did not finish")
    files = man.get("files")
    state = man.get("state_files", [])
    if not isinstance(files, dict):
        bad.append(f"files must be a table of name -> {{size, sha256}} (got {type(files).__name__})")
        files = {}
    elif not files:
        bad.append("files is empty: the manifest lists no output")
    if not isinstance(state, list):
        bad.append(f"state_files must be a list of names (got {type(state).__name__})")
        state = []
    key = os.environ.get(HMAC_ENV)
    if key:
        import hmac

        sig = man.get("hmac")
        if not isinstance(sig, str):
            bad.append(f"unsigned, but {HMAC_ENV} is set: a signed manifest is required")
        elif not hmac.compare_digest(sig, _signature(man, key)):
            bad.append("hmac signature does not match (altered, or signed with another key)")
    listed: set[str] = set()
    for name, meta in files.items():
        if not _safe_rel(name):
            bad.append(f"{_short(name)}: not a plain relative file name (refused, not read)")
            continue
        listed.add(name)
        if not (isinstance(meta, dict) and isinstance(meta.get("size"), int)
                and not isinstance(meta.get("size"), bool) and isinstance(meta.get("sha256"), str)
                and re.fullmatch(r"[0-9a-f]{64}", meta["sha256"])):
            bad.append(f"{name}: malformed entry (want {{\"size\": int, \"sha256\": hex}}, "
                       f"got {_short(meta)})")
            continue
        st = _regular(out, name)
        if st is None:
            kind = "missing" if not os.path.lexists(out / name) else \
                "not a regular file (a symbolic link, folder or other entry)"
            bad.append(f"{name}: listed in the manifest but {kind}")
        elif st.st_size != meta["size"]:
            bad.append(f"{name}: size differs from the manifest")
        else:
            try:
                if _hash_nofollow(out / name) != meta["sha256"]:
                    bad.append(f"{name}: sha256 differs from the manifest")
            except OSError as exc:
                bad.append(f"{name}: cannot be read ({exc.strerror})")
    state_names: set[str] = set()
    for name in state:
        if not _safe_rel(name):
            bad.append(f"state file {_short(name)}: not a plain relative file name")
            continue
        state_names.add(name)
        if _regular(out, name) is None:
            bad.append(f"{name}: state file listed in the manifest but missing or not a "
                       f"regular file")
    present, walk_problems = _present(out)
    bad += walk_problems
    for rel, kind in sorted(present.items()):
        if rel in listed or rel in state_names:
            continue
        if kind == "folder":
            if not any(n.startswith(rel + "/") for n in listed | state_names):
                bad.append(f"{rel}/: a folder that is not part of this run")
        elif kind == "symlink":
            bad.append(f"{rel}: a symbolic link, not part of this run (never followed)")
        elif kind == "special":
            bad.append(f"{rel}: a device, FIFO or socket, not part of this run")
        else:
            bad.append(f"{rel}: present but not listed in the manifest (added, or left by "
                       f"an earlier run)")
    return bad


def verified_files(out_dir: str | Path) -> list[str] | None:
    """The output files of a complete run (as listed in its manifest), or None when
    :func:`verify` finds any problem: the one door through which the report reads a
    results folder."""
    if verify(out_dir):
        return None
    man, _ = read_manifest(out_dir)
    return sorted(man["files"]) if man else None


def extras(out_dir: str | Path) -> list[str]:
    """Visible files of ``out_dir`` that the manifest does not list (left by an earlier
    run with another configuration, or added by hand); empty without a manifest."""
    out = Path(out_dir)
    man, _ = read_manifest(out)
    if man is None or not isinstance(man.get("files"), dict):
        return []
    listed = set(man["files"]) | {n for n in man.get("state_files", []) if isinstance(n, str)}
    present, _ = _present(out)
    return sorted(r for r, kind in present.items() if kind == "file" and r not in listed)


write_text_atomic = write_text  # the name workflows/_entry.py looks for
