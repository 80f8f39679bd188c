"""The command line stays light: building the parser (every ``--help``) imports no
numerical or schema library, and a single evaluation imports only what it uses.
(Import sets, not timings: timings live in ``make bench``.)"""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "numba", "scipy", "pandas", "pydantic", "matplotlib", "casadi", "cvxpy",
         "optuna", "joblib")

PROBE = """
import json, sys
from pegvib_opt.cli import {what}
{call}
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))
"""


def _loaded(what: str, call: str) -> list[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    code = PROBE.format(what=what, call=call, heavy=HEAVY)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_parser_imports_no_heavy_library():
    assert _loaded("build_parser", "build_parser()") == []


def test_one_engagement_imports_no_schema_plotting_or_casadi():
    call = ("import io, contextlib\nwith contextlib.redirect_stdout(io.StringIO()):\n"
            "    assert main(['engage', '--json', '--t-max-s', '5']) == 0")
    loaded = _loaded("main", call)
    assert "numba" in loaded  # it does run the compiled bench
    for lib in ("pydantic", "matplotlib", "casadi", "cvxpy", "optuna", "pandas"):
        assert lib not in loaded


def test_config_commands_list_every_study_with_a_schema():
    from pegvib_opt.cli.configs import _STUDIES
    from pegvib_opt.schemas import STUDIES

    assert sorted(_STUDIES) == sorted(s.replace("_", "-") for s in STUDIES)
