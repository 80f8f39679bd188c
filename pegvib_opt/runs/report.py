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

import base64
import html
import json
import os
import shlex
import stat
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import pandas as pd

from ..claims import VERDICTS
from ..errors import ParameterError

__all__ = ["STUDIES", "VERDICT_ORDER", "StudyInfo", "StudyReport", "Report", "find_studies",
           "collect", "render_html", "write_report", "default_output", "check_output",
           "is_study_folder"]


@dataclass(frozen=True)
class StudyInfo:
    """What the report shows of one study: its usual folder name under ``results/``, a
    title, its ``pegvib-opt`` command (also its make target), its claims table and its
    key figures (stems)."""

    folder: str
    title: str
    make_target: str
    table: str
    key_figures: tuple[str, ...]

    @property
    def command(self) -> str:
        """The ``pegvib-opt`` subcommand that runs the study."""
        return self.make_target


STUDIES: tuple[StudyInfo, ...] = (
    StudyInfo("frequency_ratio", "Chapter 3 — frequency ratio k and phase θ",
              "study-frequency-ratio", "reproduction.csv",
              ("fig3_10", "fig3_12", "robust_k", "engagement_time_cdf")),
    StudyInfo("impact", "Chapter 2 — normal impulse and departure angle",
              "study-impact", "claims.csv", ("fig2_09_Pn", "fig2_10_gamma")),
    StudyInfo("placement", "Chapter 2 — configuration, chamfer and placement optimisation",
              "optimise-placement", "", ("pareto_front", "placement_map_on_axis_Pn")),
    StudyInfo("engagement", "Chapter 4 — force-based engagement on the simulated bench",
              "study-engagement", "reproduction.csv",
              ("points", "ablation", "monte_carlo_search_time")),
    StudyInfo("strategies", "Search strategies (Lissajous, spiral, raster, user path)",
              "study-strategies", "reproduction.csv",
              ("cdf_capture_bench", "best_paths_capture_bench", "p95_vs_ratio_capture_bench",
               "bench_vs_field_capture_bench")),
    StudyInfo("codesign", "Co-design of chamfer, vibration and placement",
              "study-codesign", "claims.csv", ("front_2d", "front_pairwise")),
)

#: verdicts by meaning: agreement first, then partial, disagreement, undecided, and the
#: rows that confirm nothing (inputs, modelling choices, calibrations, references)
VERDICT_ORDER: tuple[str, ...] = ("reproduced", "holds", "close", "partly", "differs",
                                  "contradicted", "unstable", "input", "model", "calibrated",
                                  "reference", "n/a")
assert set(VERDICT_ORDER) == set(VERDICTS), "VERDICT_ORDER must cover claims.VERDICTS"

#: files whose presence marks a study folder (a killed run may leave only the config)
MARKERS = ("manifest.json", "provenance.json", "effective_config.toml")
CONFIG = "effective_config.toml"
_MAX_TABLE_ROWS = 60
_MAX_SMALL_FILE = 4 << 20  # provenance / config read from an unverified folder
_MAX_DEPTH = 8
_MAX_FOLDERS = 20_000


@dataclass(frozen=True)
class StudyReport:
    """One study's state and content. ``status`` is ``ok``, ``missing``,
    ``incomplete`` or ``stale``; ``problems`` says why when it is not ``ok`` (for a
    stale run: what changed). ``folder`` is the study folder as found below the given
    folders; ``overrides`` the ``--set`` lines of the run; ``config`` its
    ``effective_config.toml`` when there is one; ``config_diff`` the configuration keys
    whose value differs from the current defaults (``key: run -> now``)."""

    info: StudyInfo
    status: str
    problems: tuple[str, ...] = ()
    provenance: dict = field(default_factory=dict)
    table: pd.DataFrame | None = None
    verdicts: dict = field(default_factory=dict)
    figures: tuple[Path, ...] = ()
    csvs: tuple[Path, ...] = ()
    pdfs: tuple[Path, ...] = ()
    folder: Path | None = None
    overrides: tuple[str, ...] = ()
    config: Path | None = None
    config_diff: tuple[str, ...] = ()

    @property
    def rebuild(self) -> str:
        """The command line that (re)builds this study, as a pip user runs it."""
        folder = self.folder if self.folder is not None else Path(self.info.folder)
        cfg = f" --config {shlex.quote((folder / CONFIG).as_posix())}" if self.config else ""
        return f"pegvib-opt {self.info.command}{cfg} --out {shlex.quote(folder.as_posix())}"


@dataclass(frozen=True)
class Report:
    """Every study's :class:`StudyReport`, the folders searched (``root`` is the first),
    and the current code identity (commit and version) against which staleness was
    judged."""

    root: Path
    studies: tuple[StudyReport, ...]
    current_commit: str
    current_version: str
    base: Path = Path(".")
    dirs: tuple[Path, ...] = ()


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


def _changed(prov: dict, commit: str, version: str, code: str) -> tuple[bool, list[str]]:
    """Whether the code that made a run differs from the current code, and what
    differs. Judged by ``code_version`` (package version + hash of the package's
    source) when the provenance has it, else by git commit (a commit that changed only
    docs or tests does not make results stale when the code version is recorded)."""
    made_code = str(prov.get("code_version", "") or "")
    made = str(prov.get("git_commit", "") or "")
    pv = str(prov.get("package_version", "") or "")
    if made_code and code:
        stale = made_code != code
    elif commit not in ("", "unknown") and made:
        stale = made.split("-")[0] != commit.split("-")[0]
    else:
        stale = bool(version and pv and pv != version)
    if not stale:
        return False, []
    out = []
    if version and pv and pv != version:
        out.append(f"package version: made by {pv}, current is {version}")
    if made and commit not in ("", "unknown") and made.split("-")[0] != commit.split("-")[0]:
        out.append(f"git commit: made at {made[:12]}, current is {commit[:12]}")
    if made_code and code and made_code != code:
        out.append(f"code version (package source hash): made by {made_code}, current is {code}")
    return True, out or ["made by other code than the current one"]


def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(d, Mapping):
        return {prefix: d}
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping) and v:
            out.update(_flatten(v, key))
        else:
            out[key] = v
    return out


def _short(v: Any) -> str:
    r = json.dumps(v, default=str) if not isinstance(v, str) else repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def _config_diff(run_cfg: Mapping | None, now: Mapping | None,
                 overrides: Sequence[str]) -> tuple[str, ...]:
    """Keys whose value in the run's configuration differs from ``now`` (the current
    defaults), each ``key: run -> now``, marked when the run set it with ``--set``."""
    if not isinstance(run_cfg, Mapping) or not isinstance(now, Mapping):
        return ()
    a, b = _flatten(run_cfg), _flatten(now)
    set_keys = {o.partition("=")[0].strip() for o in overrides}
    out = []
    for k in sorted(set(a) | set(b)):
        if k in a and k in b and a[k] == b[k]:
            continue
        if k in b and b[k] is None and k not in a:  # "unset" keys are omitted from the file
            continue
        ra = _short(a[k]) if k in a else "(absent)"
        rb = _short(b[k]) if k in b else "(no such key now)"
        how = " (--set)" if k in set_keys else ""
        out.append(f"{k}: {ra} -> {rb}{how}")
    return tuple(out)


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


_CSS = """
*{box-sizing:border-box}
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;max-width:1100px;
margin:1.5em auto;padding:0 1em;color:#222;line-height:1.45;overflow-wrap:break-word}
h1{font-size:1.6em;margin-bottom:.2em} h2{font-size:1.3em;border-bottom:1px solid #ccc;
padding-bottom:.2em;margin-top:2em}
.scroll{overflow-x:auto;max-width:100%;-webkit-overflow-scrolling:touch}
table{border-collapse:collapse;font-size:.85em;margin:.5em 0}
td,th{border:1px solid #ddd;padding:3px 6px;vertical-align:top;text-align:left}
th{background:#f3f3f3} .ok{color:#1a7f37} .missing,.incomplete{color:#b42318}
.stale{color:#b54708} .badge{font-weight:600;white-space:nowrap}
figure{margin:1em 0;max-width:100%} figure img{display:block;max-width:100%;height:auto;
border:1px solid #eee} figure a{display:inline-block;max-width:100%}
figcaption{font-size:.85em;color:#555} details{margin:.5em 0}
code{background:#f5f5f5;padding:0 3px;overflow-wrap:anywhere}
pre{background:#f5f5f5;padding:.4em .6em;overflow-x:auto;white-space:pre}
.verdict-reproduced,.verdict-holds{background:#e7f6ec} .verdict-close,.verdict-partly
{background:#fff6e0} .verdict-differs,.verdict-contradicted,.verdict-unstable
{background:#fde8e8} .verdict-input,.verdict-model,.verdict-calibrated,.verdict-reference
{background:#eef2f6}
@media (max-width:600px){body{margin:.5em auto;padding:0 .6em} h1{font-size:1.3em}
table{font-size:.78em} table.summary{min-width:40em} table.claims{min-width:46em}}
"""


def _img_tag(path: Path) -> str:
    data = base64.b64encode(_read_regular(path)).decode("ascii")
    alt = html.escape(path.stem)
    return f'<img alt="{alt}" src="data:image/png;base64,{data}">'


def _verdict_items(verdicts: Mapping[str, int]) -> list[tuple[str, int]]:
    rank = {v: i for i, v in enumerate(VERDICT_ORDER)}
    return sorted(verdicts.items(), key=lambda kv: (rank.get(str(kv[0]), len(rank)), str(kv[0])))


def _verdict_text(verdicts: Mapping[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in _verdict_items(verdicts))


def _table_html(df: pd.DataFrame) -> str:
    cols = [c for c in ("claim", "paper", "ours", "verdict", "rule", "reason") if c in df.columns]
    cols = cols or list(df.columns)
    rows = []
    for _, r in df.head(_MAX_TABLE_ROWS).iterrows():
        first = str(r.get("verdict", "")).split(" ")[0].rstrip(",")
        cls = f' class="verdict-{html.escape(first)}"' if "verdict" in df.columns else ""
        rows.append(f"<tr{cls}>" + "".join(f"<td>{html.escape(str(r[c]))}</td>" for c in cols)
                    + "</tr>")
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
    more = (f"<p>… {len(df) - _MAX_TABLE_ROWS} more rows in the CSV.</p>"
            if len(df) > _MAX_TABLE_ROWS else "")
    return (f'<div class="scroll"><table class="claims"><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table></div>{more}")


def _link(rep: Report, path: Path, text: str | None = None) -> str:
    return (f'<a href="{html.escape(_rel(rep, path))}">'
            f"{html.escape(text if text is not None else path.name)}</a>")


def _study_html(rep: Report, i: int, s: StudyReport) -> str:
    info = s.info
    where = f" — <code>{html.escape(str(s.folder))}</code>" if s.folder is not None else ""
    parts = [f'<h2 id="s{i}">{html.escape(info.title)} '
             f'<span class="badge {s.status}">[{s.status}]</span></h2>'
             f"<p>Folder{where}</p>"]
    if s.problems:
        what = "What changed" if s.status == "stale" else \
            "What is missing" if s.status == "incomplete" else "Why"
        parts.append(f"<p><b>{what}:</b></p><ul>"
                     + "".join(f"<li>{html.escape(p)}</li>" for p in s.problems) + "</ul>")
    if s.status != "ok" and info.command:
        parts.append(f"<p>Rebuild with:</p><pre>{html.escape(s.rebuild)}</pre>")
    if s.config is not None or s.overrides:
        cfg = (f" (configuration: {_link(rep, s.config)})" if s.config is not None else "")
        sets = ("<ul>" + "".join(f"<li><code>--set {html.escape(o)}</code></li>"
                                 for o in s.overrides) + "</ul>") if s.overrides else \
            "<p>none: the study file as given.</p>"
        parts.append(f"<p><b>Overrides</b>{cfg}:</p>{sets}")
    if s.config_diff:
        parts.append(f"<details{' open' if s.status == 'stale' else ''}><summary>"
                     f"{len(s.config_diff)} configuration key(s) differ from the current "
                     "defaults (run → now)</summary><ul>"
                     + "".join(f"<li><code>{html.escape(d)}</code></li>" for d in s.config_diff)
                     + "</ul></details>")
    if s.status in ("missing", "incomplete"):
        return "\n".join(parts)
    p = s.provenance
    parts.append(
        f"<p>Made {html.escape(str(p.get('created_utc', '?')))} by version "
        f"{html.escape(str(p.get('package_version', '?')))}, commit "
        f"<code>{html.escape(str(p.get('git_commit', '?'))[:12])}</code>, "
        f"wall time {html.escape(str(p.get('wall_time_s', '?')))} s; seeds "
        f"<code>{html.escape(json.dumps(p.get('seeds', {}), default=str))}</code>.</p>")
    if s.verdicts:
        parts.append(f"<p><b>Verdicts:</b> {html.escape(_verdict_text(s.verdicts))}</p>")
    if s.table is not None:
        parts.append(_table_html(s.table))
    for f in s.figures:
        pdf = f.with_suffix(".pdf")
        extra = f" · {_link(rep, pdf, 'PDF')}" if pdf in s.pdfs else ""
        parts.append(f'<figure><a href="{html.escape(_rel(rep, f))}" title="open at full size">'
                     f"{_img_tag(f)}</a><figcaption>{html.escape(f.name)} "
                     f"({_link(rep, f, 'full size')}{extra})</figcaption></figure>")
    if s.csvs:
        links = ", ".join(_link(rep, c) for c in s.csvs)
        parts.append(f"<details><summary>{len(s.csvs)} CSV tables</summary><p>{links}</p>"
                     "</details>")
    return "\n".join(parts)


def _rel(rep: Report, path: Path) -> str:
    """A relative link to ``path`` from the page's folder, every component percent-encoded
    (a ``:`` can never make it a ``javascript:`` or other scheme link)."""
    from urllib.parse import quote

    rel = Path(os.path.relpath(path.absolute(), rep.base.absolute())).as_posix()
    return "/".join(quote(part, safe="") for part in rel.split("/"))


def render_html(rep: Report, *, base: str | Path | None = None) -> str:
    """The whole page as one string (no external resource). Links to CSVs, PNGs, PDFs
    and configuration files are relative to ``base``, the folder the page will be
    written to (default: the first folder searched)."""
    rep = replace(rep, base=Path(base) if base is not None else rep.root)
    counts: dict[str, int] = {}
    for s in rep.studies:
        counts[s.status] = counts.get(s.status, 0) + 1
    order = {k: i for i, k in enumerate(("ok", "stale", "incomplete", "missing"))}
    summary_rows = "".join(
        f'<tr><td><a href="#s{i}">{html.escape(s.info.title)}</a></td>'
        f"<td><code>{html.escape(str(s.folder) if s.folder is not None else '')}</code></td>"
        f'<td class="{s.status}">{s.status}</td><td>'
        + html.escape(_verdict_text(s.verdicts))
        + "</td><td>" + (f"<code>{html.escape(s.rebuild)}</code>"
                         if s.status != "ok" and s.info.command else "") + "</td></tr>"
        for i, s in enumerate(rep.studies))
    body = "\n".join(_study_html(rep, i, s) for i, s in enumerate(rep.studies))
    dirs = ", ".join(str(d) for d in (rep.dirs or (rep.root,)))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>pegvib_opt — report of a run</title><style>{_CSS}</style></head><body>
<h1>pegvib_opt — report of a run</h1>
<p>Reproduction and design studies after H.-T. Liao, <i>Vibration as an aid in robotic
peg-in-hole assembly</i> (NJIT, 1995), found below <code>{html.escape(dirs)}</code>.
Current code: version {html.escape(rep.current_version)}, commit
<code>{html.escape(rep.current_commit[:12])}</code>. Studies:
{html.escape(", ".join(f"{counts[k]} {k}" for k in sorted(counts, key=lambda k: order.get(k, 9))))}.
Click a figure to open it at full size.</p>
<div class="scroll"><table class="summary"><thead><tr><th>study</th><th>folder</th><th>status</th>
<th>verdicts</th><th>rebuild</th></tr></thead>
<tbody>{summary_rows}</tbody></table></div>
<p>Verdict rules: <i>reproduced</i> / <i>close</i> / <i>differs</i> compare a number with the
paper's (rule column); <i>holds</i> / <i>partly</i> / <i>contradicted</i> judge a statement
by evidence; <i>unstable</i> means the verdict moved with a numerical setting; <i>input</i>,
<i>model</i>, <i>calibrated</i> and <i>reference</i> mark rows that restate an input, a
modelling choice or a fitted value, or give our number where the paper has none, and so
confirm nothing.</p>
{body}
</body></html>
"""


def write_report(root: str | Path | Sequence[str | Path] = "results",
                 out: str | Path | None = None, *, report: Report | None = None) -> Path:
    """Write the page of ``report`` (default: :func:`collect` of ``root``) to ``out``
    (default :func:`default_output`); never inside a study folder (ParameterError)."""
    dirs = [root] if isinstance(root, (str, os.PathLike)) else list(root)
    path = check_output(out) if out is not None else default_output(dirs)
    rep = collect(dirs) if report is None else report
    from ._io import write_text

    return write_text(path, render_html(rep, base=path.parent))
