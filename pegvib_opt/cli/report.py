"""``pegvib-opt report DIR...``: one HTML page of every study found below the folders."""

from __future__ import annotations

import argparse


def register(sub) -> None:
    p = sub.add_parser(
        "report", help="one self-contained HTML page of every study found below the given "
        "folders: tables, key figures, overrides and provenance",
        description="Find the studies (folders with manifest.json, provenance.json or "
        "effective_config.toml) anywhere below DIR... and write one self-contained HTML "
        "page of them (figures embedded and linked at full size, CSVs linked); "
        "incomplete (killed), stale and missing studies are listed with the command that "
        "rebuilds them. The page is never written inside a study folder.")
    p.add_argument("dirs", nargs="*", metavar="DIR",
                   help="results folders or study folders (default: results)")
    p.add_argument("--results", action="append", default=None,
                   help=argparse.SUPPRESS)  # deprecated alias of DIR
    p.add_argument("--out", default=None,
                   help="output HTML file (default: <DIR>.html beside a single study "
                   "folder, <DIR>/report.html in a parent folder, ./report.html for several)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    import sys
    from pathlib import Path

    from ..errors import ParameterError
    from ..runs.report import check_output, collect, default_output, write_report
    from ..schemas import study_defaults

    dirs = list(args.dirs or [])
    if args.results:
        dirs += args.results
    dirs = dirs or ["results"]
    for d in dirs:
        if not str(d).strip():
            raise ParameterError("DIR must not be empty (got '')")
        if not Path(d).is_dir():
            what = "does not exist" if not Path(d).exists() else "is not a folder"
            raise ParameterError(f"DIR must be an existing folder (got {str(d)!r}: {what})")
    if args.out is not None and not str(args.out).strip():
        raise ParameterError("--out must be a file name, not empty (got '')")
    out = check_output(args.out) if args.out is not None else default_output(dirs)
    rep = collect(dirs, defaults=study_defaults)  # one read (checksums) for page and summary
    path = write_report(dirs, out, report=rep)
    for s in rep.studies:
        extra = f" ({'; '.join(s.problems)})" if s.problems else ""
        print(f"{s.info.folder:<16} {s.status:<10} {s.folder}{extra}")
        if s.status != "ok" and s.info.command:
            print(f"{'':<16} rebuild: {s.rebuild}")
    print(f"wrote {path}")
    if args.results:  # after the work: an error stays one line
        print("pegvib-opt report: --results is deprecated; give the folders as arguments "
              "(pegvib-opt report DIR...)", file=sys.stderr)
    return 0
