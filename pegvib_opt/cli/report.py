"""``pegvib-opt report``: one HTML page of every study's results."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "report", help="write results/report.html: every study's tables, key figures and "
        "provenance on one self-contained page",
        description="Collect the results folder into one self-contained HTML page "
        "(figures embedded, CSVs linked); missing, incomplete or stale studies are listed.")
    p.add_argument("--results", default="results", help="results folder (default: results)")
    p.add_argument("--out", default=None,
                   help="output HTML file (default: <results>/report.html)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from pathlib import Path

    from ..errors import ParameterError
    from ..runs.report import collect, write_report

    if not str(args.results).strip():
        raise ParameterError("--results must not be empty (got '')")
    if args.out is not None and not str(args.out).strip():
        raise ParameterError("--out must be a file name, not empty (got '')")
    root = Path(args.results)
    if not root.is_dir():
        raise ParameterError(f"--results must be an existing folder (got {str(root)!r})")
    rep = collect(root)  # one read of the folder (checksums) for the page and the summary
    path = write_report(root, args.out, report=rep)
    for s in rep.studies:
        extra = f" ({'; '.join(s.problems)})" if s.problems else ""
        print(f"{s.info.folder:<16} {s.status}{extra}")
    print(f"wrote {path}")
    return 0
