"""The compile notice of :mod:`pegvib_opt._jit`: one line per kernel compiled, none when
a kernel is loaded from its cache."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

KERNEL = '''
from pegvib_opt._jit import njit

@njit(cache=True)
def _helper(x):
    return x + 1.0

@njit(cache=True)
def twice(x):
    return 2.0 * _helper(x)
'''

RUN = '''
from pegvib_opt.runs.log import configure_logging
configure_logging()  # what pegvib-opt and the studies do
import pegvib_opt.fake_kernels as m
print(m.twice(1.0), m.twice(2.0), m.twice(3.0))
'''


def test_first_compile_logs_one_line_and_a_cached_kernel_none(tmp_path):
    # a kernel module named like the package's own (the notice is for pegvib_opt.*
    # kernels), in a namespace folder of its own next to the real package
    pkg = tmp_path / "pegvib_opt"
    pkg.mkdir()
    (pkg / "fake_kernels.py").write_text(textwrap.dedent(KERNEL))
    import pegvib_opt

    # the real package must be the one found: extend its search path instead
    first = _run_with_path(tmp_path, pegvib_opt)
    assert first.returncode == 0, first.stderr
    assert first.stdout.split() == ["4.0", "6.0", "8.0"]
    lines = [x for x in first.stderr.splitlines() if "compiling the numba kernel" in x]
    # the outer kernel once; the helper compiles inside it and is not announced again
    assert len(lines) == 1, first.stderr
    assert "pegvib_opt.fake_kernels.twice" in lines[0] and " INFO " in lines[0]
    again = _run_with_path(tmp_path, pegvib_opt)
    assert again.returncode == 0, again.stderr
    assert "compiling" not in again.stderr  # loaded from the cache: silent


def _run_with_path(tmp: Path, pkg) -> subprocess.CompletedProcess:
    extend = f"import pegvib_opt\npegvib_opt.__path__.append({str(tmp / 'pegvib_opt')!r})\n"
    code = RUN.replace("import pegvib_opt.fake_kernels as m",
                       extend + "import pegvib_opt.fake_kernels as m")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp / "cache"),
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-c", code], env=env,
                          capture_output=True, text=True, timeout=120)
