"""Finding study folders for the report (:mod:`pegvib_opt.runs.report`) and reading
their small files safely: :func:`find_studies` below any folders (no symbolic link
followed), which study a folder holds (:func:`_identify`), and where the page may go
(:func:`default_output`, :func:`check_output`: never inside a study folder)."""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..errors import ParameterError
from .report_model import CONFIG, STUDIES, StudyInfo

__all__ = ["MARKERS", "is_study_folder", "find_studies", "check_output", "default_output"]

#: files whose presence marks a study folder (a killed run may leave only the config)
MARKERS = ("manifest.json", "provenance.json", "effective_config.toml")
_MAX_SMALL_FILE = 4 << 20  # provenance / config read from an unverified folder
_MAX_DEPTH = 8
_MAX_FOLDERS = 20_000


def _lstat(path: Path) -> os.stat_result | None:
    try:
        return os.lstat(path)
    except OSError:
        return None


def is_study_folder(folder: str | Path) -> bool:
    """Whether ``folder`` holds a study's marker (``manifest.json``, ``provenance.json``
    or ``effective_config.toml``, as an entry of any kind: a link is never followed)."""
    return any(_lstat(Path(folder) / m) is not None for m in MARKERS)


def find_studies(dirs: Sequence[str | Path]) -> list[Path]:
    """Every study folder at or below ``dirs`` (in the order found, each once). No
    symbolic link is followed (a link to a folder is listed, to be reported as such),
    hidden folders are skipped and a study folder's own sub-folders are not searched
    (they belong to it)."""
    found: list[Path] = []
    seen: set[tuple[int, int]] = set()
    n = 0
    for top in dirs:
        stack = [(Path(top), 0)]
        while stack:
            d, depth = stack.pop()
            st = _lstat(d)
            if st is not None and depth == 0 and stat.S_ISLNK(st.st_mode) and d.is_dir():
                found.append(d)  # given as a link: reported (never followed)
                continue
            if st is None or not stat.S_ISDIR(st.st_mode) or (st.st_dev, st.st_ino) in seen:
                continue
            seen.add((st.st_dev, st.st_ino))
            if is_study_folder(d):
                found.append(d)
                continue
            n += 1
            if depth >= _MAX_DEPTH or n > _MAX_FOLDERS:
                continue
            try:
                entries = [e for e in os.scandir(d) if not e.name.startswith(".")]
                subs = sorted((e for e in entries if e.is_dir(follow_symlinks=False)),
                              key=lambda e: e.name, reverse=True)
                # a link to a folder is listed (as incomplete: never followed), not searched
                found += sorted(d / e.name for e in entries
                                if e.is_symlink() and e.is_dir(follow_symlinks=True))
            except OSError:
                continue
            stack += [(d / e.name, depth + 1) for e in subs]
    return found


def _read_regular(path: Path, limit: int | None = None) -> bytes:
    """Bytes of a regular file, never through a symbolic link (O_NOFOLLOW)."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise OSError(f"{path.name} is not a regular file")
        if limit is not None and st.st_size > limit:
            raise OSError(f"{path.name} is larger than {limit >> 20} MiB")
        return fh.read()


def _json_file(path: Path) -> dict | None:
    try:
        doc = json.loads(_read_regular(path, _MAX_SMALL_FILE).decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    return doc if isinstance(doc, dict) else None


def _config_text(folder: Path) -> str | None:
    try:
        return _read_regular(folder / CONFIG, _MAX_SMALL_FILE).decode("utf-8")
    except (OSError, UnicodeDecodeError):
        return None


def _header(text: str) -> tuple[str | None, tuple[str, ...]]:
    """The study named and the ``--set`` lines in the header comment that
    ``effective_config.toml`` starts with."""
    name, sets = None, []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        body = line[1:].strip()
        if body.startswith("Effective configuration of "):
            name = body[len("Effective configuration of "):].split(":", 1)[0].strip()
        elif body.startswith("--set "):
            sets.append(body[len("--set "):].strip())
    return name, tuple(sets)


def _info_for(name: str | None) -> StudyInfo | None:
    if not isinstance(name, str):
        return None
    n = name.strip().lower()
    for pre in ("study-", "study_", "optimise-", "optimise_"):
        if n.startswith(pre):
            n = n[len(pre):]
    n = n.replace("-", "_")
    return next((s for s in STUDIES if s.folder == n), None)


def _identify(folder: Path, prov: Mapping | None, config_name: str | None,
              manifest: Mapping | None) -> StudyInfo:
    names = [prov.get("study") if prov else None, config_name]
    if manifest and isinstance(manifest.get("provenance"), Mapping):
        names.insert(1, manifest["provenance"].get("study"))
    own = folder.name if folder.name not in ("", ".", "..") else folder.resolve().name
    for n in (*names, own):
        info = _info_for(n)
        if info is not None:
            return info
    label = next((n for n in names if isinstance(n, str) and n), own)
    return StudyInfo(str(label)[:80], f"Study {str(label)[:80]}", "", "", ())


def _inside_study(path: Path) -> Path | None:
    """The study folder that ``path`` (a file to write) would land in, if any."""
    try:
        parent = path.parent.resolve()
    except OSError:
        return None
    for anc in (parent, *parent.parents):
        if is_study_folder(anc):
            return anc
    return None


def check_output(out: str | Path) -> Path:
    """``out`` as the page's path, refused (ParameterError) inside a study folder: a
    file added there makes the run fail ``verify-results``."""
    path = Path(out)
    if str(out).strip() == "" or path.name in ("", ".", ".."):
        raise ParameterError(f"--out must be a file name (got {str(out)!r})")
    study = _inside_study(path)
    if study is not None:
        raise ParameterError(f"--out must not be inside a study folder (got {str(out)!r}, "
                             f"inside {str(study)!r}, where an added file makes the run "
                             "fail verify-results); write it beside the folder")
    return path


def default_output(dirs: Sequence[str | Path]) -> Path:
    """Where the page goes by default: ``<DIR>.html`` beside a single study folder,
    ``<DIR>/report.html`` in a single parent folder, ``report.html`` in the current
    folder for several folders; never inside a study folder (ParameterError)."""
    ds = [Path(d) for d in dirs]
    if len(ds) == 1:
        d = ds[0]
        if is_study_folder(d):
            name = d.resolve().name or "report"
            return check_output(d.resolve().parent / f"{name}.html" if d.name in ("", ".", "..")
                                else d.parent / f"{d.name}.html")
        return check_output(d / "report.html")
    return check_output(Path("report.html"))
