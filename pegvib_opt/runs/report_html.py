"""The report's one self-contained HTML page (:func:`render_html`): a summary table,
then each study's status, what changed or is missing, overrides, provenance, claims
table, embedded key figures and links to its files (relative to the page)."""

from __future__ import annotations

import base64
import html
import json
import os
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import pandas as pd

from .report_discovery import _read_regular
from .report_model import VERDICT_ORDER, Report, StudyReport

__all__ = ["render_html"]

_MAX_TABLE_ROWS = 60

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
