"""The one command-line entry shared by every study (private).

``studies/<name>.py`` and ``pegvib-opt study-<name>`` both end here: parse
``--config``/``--out``/``--no-progress``, load the TOML, run, print a summary;
bad input is one line on stderr and exit status 2, Ctrl-C exit status 130.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..config import load_toml
from ..errors import ModelError, ParameterError

RunFn = Callable[..., Mapping[str, Any]]


def study_main(
    argv: Sequence[str] | None,
    *,
    name: str,
    description: str,
    default_config: str,
    default_out: str,
    run: RunFn,
    summary: Callable[[Mapping[str, Any]], str] | None = None,
) -> int:
    p = argparse.ArgumentParser(prog=name, description=description)
    p.add_argument("--config", default=default_config, help="study TOML file")
    p.add_argument("--out", default=default_out, help="output folder")
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")
    args = p.parse_args(argv)
    try:
        res = run(load_toml(args.config), Path(args.out), progress=not args.no_progress)
    except (ParameterError, ModelError) as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{name}: interrupted; finished parts are kept, rerun to resume", file=sys.stderr)
        return 130
    if summary is not None:
        print(summary(res))
    wall = res.get("wall_time_s")
    print(f"wrote {args.out}" + (f" in {wall:.1f} s" if wall is not None else ""))
    return 0
