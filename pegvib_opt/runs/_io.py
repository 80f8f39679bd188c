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
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from ..errors import ParameterError

__all__ = ["atomic_write", "record", "start_recording", "recorded", "sha256", "write_manifest",
           "verify", "extras", "remove_temporaries", "fingerprint", "unchanged", "unrecord", "write_text", "MANIFEST", "STATE_SUFFIXES",
           "check_output_dir"]

MANIFEST = "manifest.json"
#: files that hold resumable state rather than results (listed, not checksummed)
STATE_SUFFIXES = (".journal", ".db", ".sqlite", ".sqlite3")
_TMP_SUFFIX = ".partial"

_umask = os.umask(0)
os.umask(_umask)
_recorded: dict[str, Path] | None = None
_sha_cache: dict[tuple[str, int, int, int, int], str] = {}


def atomic_write(path: str | Path, write: Callable[[Path], Any]) -> Path:
    """Call ``write(tmp)`` on a hidden temporary path beside ``path``, then move it to
    ``path`` in one step (readers see the old file or the complete new one)."""
    path = Path(path)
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


def start_recording() -> None:
    """Start a fresh record of the files written by this process (one per study run)."""
    global _recorded
    _recorded = {}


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
        if rel == MANIFEST or not p.is_file():
            continue
        if p.suffix in STATE_SUFFIXES:
            state.append(rel)
        else:
            outputs[rel] = {"size": p.stat().st_size, "sha256": sha256(p)}
    state += [p.name for p in out.iterdir() if p.suffix in STATE_SUFFIXES and p.name not in state]
    return dict(sorted(outputs.items())), sorted(state)


def write_manifest(out_dir: str | Path, *, files: Iterable[Path] | None = None,
                   extra: dict[str, Any] | None = None) -> Path:
    """Write ``manifest.json`` into ``out_dir``: ``files`` (default: every file recorded
    since :func:`start_recording`) with size and SHA-256, state files by name, and the
    contents of ``provenance.json``."""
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
    return write_text(out / MANIFEST, json.dumps(doc, indent=2, sort_keys=False) + "\n")


def extras(out_dir: str | Path) -> list[str]:
    """Visible files of ``out_dir`` that the manifest does not list (left by an earlier
    run with another configuration, or added by hand); empty without a manifest."""
    out = Path(out_dir)
    try:
        listed = set(json.loads((out / MANIFEST).read_text())["files"])
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return sorted(p.name for p in out.iterdir() if p.is_file() and not p.name.startswith(".")
                  and p.name != MANIFEST and p.suffix not in STATE_SUFFIXES
                  and not p.name.endswith(".lock") and p.name not in listed)


def verify(out_dir: str | Path) -> list[str]:
    """Problems that make ``out_dir`` an incomplete run (empty list: complete)."""
    out = Path(out_dir)
    mpath = out / MANIFEST
    if not mpath.is_file():
        return [f"{out}: no {MANIFEST}: the run did not finish (or is still running)"]
    try:
        man = json.loads(mpath.read_text())
        files = man["files"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return [f"{mpath}: unreadable ({exc})"]
    bad = []
    for name, meta in files.items():
        p = out / name
        if not p.is_file():
            bad.append(f"{name}: listed in the manifest but missing")
        elif p.stat().st_size != meta.get("size"):
            bad.append(f"{name}: size differs from the manifest")
        elif sha256(p) != meta.get("sha256"):
            bad.append(f"{name}: sha256 differs from the manifest")
    return bad


write_text_atomic = write_text  # the name workflows/_entry.py looks for


def check_output_dir(path: str | Path) -> Path:
    """Make sure ``path`` is (or can become) a writable folder, before any work.

    Creates it (with parents) and writes and removes a probe file, so a parent that
    is a file, a read-only file system or a folder without write permission is one
    :class:`ParameterError` line naming the folder and the cause.
    """
    import errno
    import os
    import tempfile

    p = Path(path)
    for anc in (p, *p.parents):
        if anc.exists():
            if not anc.is_dir():
                what = "is" if anc == p else f"is inside {str(anc)!r}, which is"
                raise ParameterError(f"output folder {str(p)!r} {what} a file, not a folder")
            break
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        cause = {errno.EROFS: "is on a read-only file system",
                 errno.EACCES: "is not writable (permission denied)",
                 errno.EPERM: "is not writable (operation not permitted)",
                 errno.ENOSPC: "is on a full file system",
                 errno.ENOTDIR: "has a file where a folder should be"}.get(
                     exc.errno, f"cannot be written ({exc.strerror})")
        raise ParameterError(f"output folder {str(p)!r} {cause}") from None
    return p
