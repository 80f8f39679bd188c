"""One self-contained HTML page of a whole run: ``results/report.html``.

:func:`collect` reads the results folder (pure: it only reads files) and gives a
:class:`Report`; :func:`render_html` turns it into one page with every study's
reproduction/claims table, its key figures (embedded as data URIs, so the page
needs no network and no other file to show them), the headline numbers, the
provenance of each run and a link to every CSV (relative, so the folder can be
moved as a whole). A study folder is read through the check of ``verify-results``
(:func:`pegvib_opt.runs._io.verify`): only a complete run's listed files are shown, no
symbolic link is followed and nothing outside the folder is read. A study that is
missing, incomplete (no ``manifest.json``, or files that differ from it) or stale (made by another commit or package version
than the current one) is listed as such rather than failing the report.
"""

from __future__ import annotations

import base64
import html
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

__all__ = ["STUDIES", "StudyInfo", "StudyReport", "Report", "collect", "render_html",
           "write_report"]


@dataclass(frozen=True)
class StudyInfo:
    """What the report shows of one study: its folder under ``results/``, a title,
    the make target that builds it, its claims table and its key figures (stems)."""

    folder: str
    title: str
    make_target: str
    table: str
    key_figures: tuple[str, ...]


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

_MAX_TABLE_ROWS = 60


@dataclass(frozen=True)
class StudyReport:
    """One study's state and content. ``status`` is ``ok``, ``missing``,
    ``incomplete`` or ``stale``; ``problems`` says why when it is not ``ok``."""

    info: StudyInfo
    status: str
    problems: tuple[str, ...] = ()
    provenance: dict = field(default_factory=dict)
    table: pd.DataFrame | None = None
    verdicts: dict = field(default_factory=dict)
    figures: tuple[Path, ...] = ()
    csvs: tuple[Path, ...] = ()
    pdfs: tuple[Path, ...] = ()


@dataclass(frozen=True)
class Report:
    """Every study's :class:`StudyReport`, the results folder, and the current code
    identity (commit and version) against which staleness was judged."""

    root: Path
    studies: tuple[StudyReport, ...]
    current_commit: str
    current_version: str
    base: Path = Path(".")


def _manifest_problems(folder: Path) -> list[str]:
    """The problems :func:`pegvib_opt.runs._io.verify` (the check of ``verify-results``) finds."""
    from ._io import verify

    return verify(folder)


def _stale_problems(prov: dict, commit: str, version: str, code: str) -> list[str]:
    """A run is stale when the code that made it differs from the current code: by
    ``code_version`` (package version + hash of the package's source) when the
    provenance has it, else by git commit. A commit that changed only docs or
    tests does not make results stale."""
    out = []
    made_code = str(prov.get("code_version", ""))
    made = str(prov.get("git_commit", ""))
    if made_code and code:
        if made_code != code:
            out.append(f"made by code {made_code}, current is {code}")
    elif commit not in ("", "unknown") and made and made.split("-")[0] != commit.split("-")[0]:
        out.append(f"made by commit {made[:12]}, current is {commit[:12]}")
    pv = prov.get("package_version")
    if version and pv and pv != version and not out:
        out.append(f"made by version {pv}, current is {version}")
    return out


def _read_study(root: Path, info: StudyInfo, commit: str, version: str,
                code: str) -> StudyReport:
    """One study folder, through the same verification as ``verify-results``: content
    (table, figures, CSV links) is shown only for a complete run, and only from files
    its manifest lists, which are regular files inside the folder (no symbolic link is
    followed); an incomplete run is listed with its problems and nothing from it."""
    import stat

    from ._io import read_manifest, verified_files

    folder = root / info.folder
    try:
        st = os.lstat(folder)
    except OSError:
        return StudyReport(info, "missing", (f"run `make {info.make_target}`",))
    if stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode):
        return StudyReport(info, "incomplete", (f"{info.folder} is not a folder (a symbolic "
                                                f"link or file; never followed)",))
    incomplete = _manifest_problems(folder)
    if incomplete:
        if not os.path.lexists(folder / "provenance.json") and \
                not os.path.lexists(folder / "manifest.json"):
            return StudyReport(info, "missing", (f"run `make {info.make_target}`",))
        return StudyReport(info, "incomplete", tuple(incomplete))
    listed = verified_files(folder) or []
    prov = None
    if "provenance.json" in listed:  # verified against its checksum just now
        try:
            prov = json.loads(_read_regular(folder / "provenance.json").decode("utf-8"))
        except (OSError, ValueError):
            prov = None
    if not isinstance(prov, dict) or not prov:
        man, _ = read_manifest(folder)
        prov = man.get("provenance") if isinstance(man, dict) else None
    if not isinstance(prov, dict) or not prov:
        return StudyReport(info, "incomplete", ("the manifest carries no provenance",))
    stale = _stale_problems(prov, commit, version, code)
    status = "stale" if stale else "ok"
    names = set(listed)
    table, verdicts = None, {}
    if info.table and info.table in names:
        try:
            table = pd.read_csv(folder / info.table, keep_default_na=False)
        except (ValueError, OSError, pd.errors.ParserError) as exc:
            return StudyReport(info, "incomplete", (f"{info.table} unreadable ({type(exc).__name__})",))
        if "verdict" in table.columns:
            first = table["verdict"].astype(str).str.split(" ").str[0].str.rstrip(",")
            verdicts = first.value_counts().to_dict()
    pngs = sorted(n for n in names if n.endswith(".png") and "/" not in n)
    chosen = [f"{s}.png" for s in info.key_figures if f"{s}.png" in names]
    figures = tuple(folder / n for n in (chosen or pngs[:4]))
    csvs = tuple(folder / n for n in sorted(names) if n.endswith(".csv") and "/" not in n)
    pdfs = tuple(folder / n for n in sorted(names) if n.endswith(".pdf") and "/" not in n)
    return StudyReport(info, status, tuple(stale), prov, table, verdicts, figures, csvs, pdfs)


def collect(root: str | Path = "results", *, studies: Sequence[StudyInfo] = STUDIES,
            current_commit: str | None = None, current_version: str | None = None,
            current_code: str | None = None) -> Report:
    """Read ``root`` (the results folder) into a :class:`Report`; never raises for a
    missing or broken study (it is reported with its status)."""
    from .. import __version__
    from .provenance import git_commit

    root = Path(root)
    commit = git_commit(Path(__file__).resolve().parent) if current_commit is None \
        else current_commit
    version = __version__ if current_version is None else current_version
    if current_code is None:
        from .identity import code_version

        current_code = code_version() if current_commit is None else ""
    return Report(root, tuple(_read_study(root, s, commit, version, current_code)
                              for s in studies), commit, version)


_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.4}
h1{font-size:1.6em;margin-bottom:.2em} h2{border-bottom:1px solid #ccc;padding-bottom:.2em;
margin-top:2em} table{border-collapse:collapse;font-size:.85em;margin:.5em 0}
td,th{border:1px solid #ddd;padding:3px 6px;vertical-align:top;text-align:left}
th{background:#f3f3f3} .ok{color:#1a7f37} .missing,.incomplete{color:#b42318}
.stale{color:#b54708} .badge{font-weight:600} figure{display:inline-block;margin:.5em;
max-width:48%} figure img{max-width:100%;border:1px solid #eee} figcaption{font-size:.8em;
color:#555} details{margin:.5em 0} code{background:#f5f5f5;padding:0 3px}
.verdict-reproduced,.verdict-holds{background:#e7f6ec} .verdict-close,.verdict-partly
{background:#fff6e0} .verdict-differs,.verdict-contradicted{background:#fde8e8}
.verdict-input,.verdict-model{background:#eef2f6}
"""


def _read_regular(path: Path) -> bytes:
    """Bytes of a regular file, never through a symbolic link (O_NOFOLLOW)."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as fh:
        if not __import__("stat").S_ISREG(os.fstat(fh.fileno()).st_mode):
            raise OSError(f"{path.name} is not a regular file")
        return fh.read()


def _img_tag(path: Path) -> str:
    data = base64.b64encode(_read_regular(path)).decode("ascii")
    alt = html.escape(path.stem)
    return f'<img alt="{alt}" src="data:image/png;base64,{data}">'


def _table_html(df: pd.DataFrame) -> str:
    cols = [c for c in ("claim", "paper", "ours", "verdict", "rule", "reason") if c in df.columns]
    cols = cols or list(df.columns)
    rows = []
    for _, r in df.head(_MAX_TABLE_ROWS).iterrows():
        first = str(r.get("verdict", "")).split(" ")[0].rstrip(",")
        cls = f' class="verdict-{html.escape(first)}"' if "verdict" in df.columns else ""
        rows.append(f"<tr{cls}>" + "".join(f"<td>{html.escape(str(r[c]))}</td>" for c in cols)
                    + "</tr>")
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    more = (f"<p>… {len(df) - _MAX_TABLE_ROWS} more rows in the CSV.</p>"
            if len(df) > _MAX_TABLE_ROWS else "")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>{more}"


def _study_html(rep: Report, s: StudyReport) -> str:
    info = s.info
    parts = [f'<h2 id="{info.folder}">{html.escape(info.title)} '
             f'<span class="badge {s.status}">[{s.status}]</span></h2>']
    if s.problems:
        parts.append("<ul>" + "".join(f"<li>{html.escape(p)}</li>" for p in s.problems)
                     + "</ul>")
    if s.status == "missing":
        return "\n".join(parts)
    p = s.provenance
    parts.append(
        f"<p>Made {html.escape(str(p.get('created_utc', '?')))} by version "
        f"{html.escape(str(p.get('package_version', '?')))}, commit "
        f"<code>{html.escape(str(p.get('git_commit', '?'))[:12])}</code>, "
        f"wall time {html.escape(str(p.get('wall_time_s', '?')))} s; seeds "
        f"{html.escape(json.dumps(p.get('seeds', {})))}.</p>")
    if s.verdicts:
        parts.append("<p><b>Verdicts:</b> " + ", ".join(
            f"{html.escape(str(k))} {v}" for k, v in sorted(s.verdicts.items())) + "</p>")
    if s.table is not None:
        parts.append(_table_html(s.table))
    for f in s.figures:
        parts.append(f"<figure>{_img_tag(f)}<figcaption>{html.escape(f.name)} "
                     f"(<a href=\"{html.escape(_rel(rep, f.with_suffix('.pdf')))}\">PDF</a>)"
                     f"</figcaption></figure>" if f.with_suffix(".pdf") in s.pdfs else
                     f"<figure>{_img_tag(f)}<figcaption>{html.escape(f.name)}</figcaption>"
                     f"</figure>")
    if s.csvs:
        links = ", ".join(f'<a href="{html.escape(_rel(rep, c))}">{html.escape(c.name)}</a>'
                          for c in s.csvs)
        parts.append(f"<details><summary>{len(s.csvs)} CSV tables</summary><p>{links}</p>"
                     "</details>")
    return "\n".join(parts)


def _rel(rep: Report, path: Path) -> str:
    """A relative link to ``path`` from the page's folder, every component percent-encoded
    (a ``:`` can never make it a ``javascript:`` or other scheme link)."""
    from urllib.parse import quote

    rel = Path(os.path.relpath(path, rep.base)).as_posix()
    return "/".join(quote(part, safe="") for part in rel.split("/"))


def render_html(rep: Report, *, base: str | Path | None = None) -> str:
    """The whole page as one string (no external resource). Links to CSVs and PDFs
    are relative to ``base``, the folder the page will be written to (default: the
    results folder)."""
    from dataclasses import replace

    rep = replace(rep, base=Path(base) if base is not None else rep.root)
    counts = {}
    for s in rep.studies:
        counts[s.status] = counts.get(s.status, 0) + 1
    summary_rows = "".join(
        f'<tr><td><a href="#{s.info.folder}">{html.escape(s.info.title)}</a></td>'
        f'<td class="{s.status}">{s.status}</td><td>'
        + html.escape(", ".join(f"{k} {v}" for k, v in sorted(s.verdicts.items())))
        + f"</td><td><code>make {s.info.make_target}</code></td></tr>"
        for s in rep.studies)
    body = "\n".join(_study_html(rep, s) for s in rep.studies)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>pegvib_opt — report of a run</title><style>{_CSS}</style></head><body>
<h1>pegvib_opt — report of a run</h1>
<p>Reproduction and design studies after H.-T. Liao, <i>Vibration as an aid in robotic
peg-in-hole assembly</i> (NJIT, 1995). Current code: version {html.escape(rep.current_version)},
commit <code>{html.escape(rep.current_commit[:12])}</code>. Studies:
{html.escape(", ".join(f"{v} {k}" for k, v in sorted(counts.items())))}.</p>
<table><thead><tr><th>study</th><th>status</th><th>verdicts</th><th>rebuild</th></tr></thead>
<tbody>{summary_rows}</tbody></table>
<p>Verdict rules: <i>reproduced</i> / <i>close</i> / <i>differs</i> compare a number with the
paper's (rule column); <i>holds</i> / <i>partly</i> / <i>contradicted</i> judge a statement
by evidence; <i>input</i> and <i>model</i> mark rows that restate an input or a modelling
choice and so confirm nothing.</p>
{body}
</body></html>
"""


def write_report(root: str | Path = "results", out: str | Path | None = None, *,
                 report: Report | None = None) -> Path:
    """Write the page of ``report`` (default: :func:`collect` of ``root``) to ``out``
    (default ``<root>/report.html``)."""
    rep = collect(root) if report is None else report
    path = Path(out) if out is not None else Path(root) / "report.html"
    from ._io import write_text

    return write_text(path, render_html(rep, base=path.parent))
