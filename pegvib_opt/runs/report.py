"""One self-contained HTML page of any results folders: ``pegvib-opt report DIR...``.

:func:`find_studies` looks for study folders anywhere below the given folders (a
study folder is one holding ``manifest.json``, ``provenance.json`` or
``effective_config.toml``, whatever its name: a run written with ``--out out`` is
found); :func:`collect` reads them (pure: it only reads files) into a
:class:`Report`; :func:`render_html` turns it into one page with every study's
reproduction/claims table, its key figures (embedded as data URIs, each a link to
its PNG file at full size), the headline numbers, the overrides of the run (the
``--set`` lines of ``effective_config.toml``) and a link to that file, the provenance
and a link to every CSV (relative, so the folders can be moved as a whole).

A study folder is read through the check of ``verify-results``
(:func:`pegvib_opt.runs._io.verify`): only a complete run's listed files are shown, no
symbolic link is followed and nothing outside the folder is read. A run that was
killed or changed since (no or invalid ``manifest.json``, files that differ from it)
is *incomplete*, with what is missing; one made by another code version is *stale*,
with what changed (package version, git commit, configuration keys). The page is
never written inside a study folder (:func:`default_output`, :func:`check_output`).
"""


from __future__ import annotations

import os
import stat
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import pandas as pd

from ..errors import ParameterError
from .report_changes import _changed, _config_diff, _flatten, _short  # noqa: F401
from .report_discovery import (  # noqa: F401
    _MAX_DEPTH,
    _MAX_FOLDERS,
    _MAX_SMALL_FILE,
    MARKERS,
    _config_text,
    _header,
    _identify,
    _info_for,
    _inside_study,
    _json_file,
    _lstat,
    _read_regular,
    check_output,
    default_output,
    find_studies,
    is_study_folder,
)
from .report_html import (  # noqa: F401
    _CSS,
    _MAX_TABLE_ROWS,
    _img_tag,
    _link,
    _rel,
    _study_html,
    _table_html,
    _verdict_items,
    _verdict_text,
    render_html,
)
from .report_model import CONFIG, STUDIES, VERDICT_ORDER, Report, StudyInfo, StudyReport

__all__ = ["STUDIES", "VERDICT_ORDER", "StudyInfo", "StudyReport", "Report", "find_studies",
           "collect", "render_html", "write_report", "default_output", "check_output",
           "is_study_folder"]


def _read_study(folder: Path, commit: str, version: str, code: str,
                defaults: Callable[[str], Mapping] | None) -> StudyReport:
    """One study folder, through the same verification as ``verify-results``: content
    (table, figures, CSV links) is shown only for a complete run, and only from files
    its manifest lists, which are regular files inside the folder (no symbolic link is
    followed); an incomplete run is listed with what is missing and nothing from it but
    its overrides and configuration file."""
    from ._io import MANIFEST, read_manifest, verified_files, verify

    st = _lstat(folder)
    if st is None or stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode):
        info = _identify(folder, None, None, None)
        return StudyReport(info, "incomplete", (f"{folder} is not a folder (a symbolic link "
                                                "or file; never followed)",), folder=folder)
    text = _config_text(folder)
    cfg_name, overrides = _header(text) if text is not None else (None, ())
    cfg_doc = None
    if text is not None:
        import tomllib

        try:
            cfg_doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError:
            cfg_doc = None
    man, _ = read_manifest(folder)
    prov_file = _json_file(folder / "provenance.json")
    info = _identify(folder, prov_file, cfg_name, man)
    has_cfg = text is not None
    problems = verify(folder)
    if problems:
        missing = []
        if not os.path.lexists(folder / MANIFEST):
            missing.append(f"no {MANIFEST}: the run did not finish (killed, failed, or "
                           "still running)")
        else:
            missing += problems
        if prov_file is None:
            missing.append("provenance.json not written")
        if not has_cfg:
            missing.append(f"{CONFIG} not written")
        if info.table and not os.path.lexists(folder / info.table):
            missing.append(f"{info.table} not written")
        figs = [f for f in info.key_figures if not os.path.lexists(folder / f"{f}.png")]
        if figs:
            missing.append("key figures not written: " + ", ".join(f"{f}.png" for f in figs))
        return StudyReport(info, "incomplete", tuple(missing), folder=folder,
                           overrides=overrides,
                           config=folder / CONFIG if has_cfg else None)
    listed = verified_files(folder) or []
    names = set(listed)
    prov = prov_file if "provenance.json" in names else None
    if not isinstance(prov, dict) or not prov:
        prov = man.get("provenance") if isinstance(man, dict) else None
    if not isinstance(prov, dict) or not prov:
        return StudyReport(info, "incomplete", ("the manifest carries no provenance",),
                           folder=folder, overrides=overrides)
    stale, changed = _changed(prov, commit, version, code)
    status = "stale" if stale else "ok"
    run_cfg = cfg_doc if CONFIG in names else None
    if run_cfg is None and isinstance(prov.get("parameters"), Mapping):
        run_cfg = prov["parameters"]
    now = None
    if defaults is not None and info.command:
        try:
            now = defaults(info.folder)
        except Exception:  # an unknown or broken schema: no comparison, never a crash
            now = None
    diff = _config_diff(run_cfg, now, overrides)
    if stale and diff:
        keys = [d.split(": ", 1)[0] + (" (--set)" if d.endswith("(--set)") else "")
                for d in diff]
        changed.append("configuration keys that differ from the current defaults: "
                       + ", ".join(keys[:12]) + (f" and {len(keys) - 12} more"
                                                 if len(keys) > 12 else ""))
    table, verdicts = None, {}
    if info.table and info.table in names:
        try:
            table = pd.read_csv(folder / info.table, keep_default_na=False)
        except (ValueError, OSError, pd.errors.ParserError) as exc:
            return StudyReport(info, "incomplete",
                               (f"{info.table} unreadable ({type(exc).__name__})",),
                               folder=folder, overrides=overrides)
    elif not info.table:
        for cand in ("reproduction.csv", "claims.csv"):
            if cand in names:
                try:
                    table = pd.read_csv(folder / cand, keep_default_na=False)
                except (ValueError, OSError, pd.errors.ParserError):
                    table = None
                break
    if table is not None and "verdict" in table.columns:
        first = table["verdict"].astype(str).str.split(" ").str[0].str.rstrip(",")
        verdicts = first.value_counts().to_dict()
    pngs = sorted(n for n in names if n.endswith(".png") and "/" not in n)
    chosen = [f"{s}.png" for s in info.key_figures if f"{s}.png" in names]
    figures = tuple(folder / n for n in (chosen or pngs[:4]))
    csvs = tuple(folder / n for n in sorted(names) if n.endswith(".csv") and "/" not in n)
    pdfs = tuple(folder / n for n in sorted(names) if n.endswith(".pdf") and "/" not in n)
    return StudyReport(info, status, tuple(changed), prov, table, verdicts, figures, csvs, pdfs,
                       folder=folder, overrides=overrides,
                       config=folder / CONFIG if CONFIG in names else None, config_diff=diff)


def collect(root: str | Path | Sequence[str | Path] = "results", *,
            studies: Sequence[StudyInfo] = STUDIES,
            current_commit: str | None = None, current_version: str | None = None,
            current_code: str | None = None,
            defaults: Callable[[str], Mapping] | None = None) -> Report:
    """Read the study folders at or below ``root`` (one folder or several) into a
    :class:`Report`; never raises for a missing or broken study (it is reported with
    its status). The known ``studies`` found nowhere are listed as missing when a
    folder given is a parent folder (not itself a study folder). ``defaults(study)``
    gives the current default configuration of a study (the command line passes the
    schemas'), against which each run's configuration is compared."""
    from .. import __version__
    from .provenance import git_commit

    dirs = (Path(root),) if isinstance(root, (str, os.PathLike)) else tuple(Path(d) for d in root)
    if not dirs:
        raise ParameterError("report needs at least one folder (got none)")
    commit = git_commit(Path(__file__).resolve().parent) if current_commit is None \
        else current_commit
    version = __version__ if current_version is None else current_version
    if current_code is None:
        from .identity import code_version

        current_code = code_version() if current_commit is None else ""
    reports = [_read_study(f, commit, version, current_code, defaults)
               for f in find_studies(dirs)]
    parents = [d for d in dirs if d.is_dir() and not d.is_symlink() and not is_study_folder(d)]
    if parents:
        have = {r.info.folder for r in reports}
        reports += [StudyReport(s, "missing", ("not found below "
                                               + ", ".join(str(d) for d in parents),),
                                folder=parents[0] / s.folder)
                    for s in studies if s.folder not in have]
    return Report(dirs[0], tuple(reports), commit, version, dirs=dirs)


def write_report(root: str | Path | Sequence[str | Path] = "results",
                 out: str | Path | None = None, *, report: Report | None = None) -> Path:
    """Write the page of ``report`` (default: :func:`collect` of ``root``) to ``out``
    (default :func:`default_output`); never inside a study folder (ParameterError)."""
    dirs = [root] if isinstance(root, (str, os.PathLike)) else list(root)
    path = check_output(out) if out is not None else default_output(dirs)
    rep = collect(dirs) if report is None else report
    from ._io import write_text

    return write_text(path, render_html(rep, base=path.parent))
