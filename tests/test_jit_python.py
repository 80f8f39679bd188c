"""Plain-Python kernels for one short command (:func:`pegvib_opt._jit.run_short`): the
same trial as the compiled kernels, numba not imported, and a job over its CPU budget
run again compiled with the same answer."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# the console script's own command line (main() with argv None), then which form of the
# kernels ran and whether numba was imported
PROBE = """
import io, contextlib, json, sys
sys.argv = ["pegvib-opt", *json.loads(sys.argv[1])]
from pegvib_opt.cli import main
from pegvib_opt import _jit
buf = io.StringIO()
with contextlib.redirect_stdout(buf):
    assert main() == 0
print(json.dumps({"out": json.loads(buf.getvalue()), "mode": _jit.kernel_mode(),
                  "numba": "numba" in sys.modules}))
"""


def _engage(args: list[str], **env: str) -> dict:
    e = {k: v for k, v in os.environ.items() if not k.startswith("PEGVIB_OPT_KERNELS")}
    e.update(env, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    p = subprocess.run([sys.executable, "-c", PROBE, json.dumps(["engage", "--json", *args])],
                       env=e, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def _same(a, b, path="") -> None:
    """Equal JSON trees, numbers within 1e-12 (relative, absolute near 0)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12), (path, a, b)
    else:
        assert a == b, (path, a, b)


@pytest.mark.parametrize("args", [
    ["--events"],  # engages after one search movement
    ["--x-mm", "4.5", "--y-mm", "-5", "--k", "0.9", "--theta-deg", "30", "--t-max-s", "8",
     "--mu", "0.3", "--events"],
])
def test_plain_python_trial_equals_the_compiled_one(args):
    py = _engage(args, PEGVIB_OPT_KERNELS="python")
    nb = _engage(args, PEGVIB_OPT_KERNELS="numba")
    assert (py["mode"], py["numba"]) == ("python", False)
    assert (nb["mode"], nb["numba"]) == ("numba", True)
    assert py["out"]["events"], "the trial has events to compare"
    _same(py["out"], nb["out"])


def test_a_trial_over_its_budget_runs_again_compiled_with_the_same_answer():
    args = ["--x-mm", "20", "--y-mm", "20", "--t-max-s", "5"]  # never engages: runs to 5 s
    auto = _engage(args, PEGVIB_OPT_KERNELS_BUDGET_S="0.02")
    nb = _engage(args, PEGVIB_OPT_KERNELS="numba")
    assert auto["mode"] == "numba" and auto["numba"]  # stopped in Python, then compiled
    _same(auto["out"], nb["out"])


def test_short_default_trial_stays_in_python():
    out = _engage([])
    assert (out["mode"], out["numba"]) == ("python", False)
    assert out["out"]["outcome"] == "engaged"


def test_use_numba_rebinds_every_module_holding_a_kernel(tmp_path):
    # two kernel modules, one importing the other's kernel by name: after use_numba
    # both names are dispatchers and the outer kernel compiles against the inner one
    pkg = tmp_path / "pegvib_opt"
    pkg.mkdir()
    (pkg / "fake_inner.py").write_text(
        "from pegvib_opt._jit import njit\n\n@njit(cache=False)\ndef inner(x):\n"
        "    return x + 1.0\n")
    (pkg / "fake_outer.py").write_text(
        "from pegvib_opt._jit import njit\nfrom pegvib_opt.fake_inner import inner\n\n"
        "@njit(cache=False)\ndef outer(x):\n    return 2.0 * inner(x)\n")
    code = f"""
import pegvib_opt, sys
pegvib_opt.__path__.append({str(pkg)!r})
from pegvib_opt import _jit
assert _jit.run_short(lambda: _jit.kernel_mode()) == "python"
import pegvib_opt.fake_outer as o
plain = o.outer(1.0)
assert type(o.outer).__name__ == "function" and "numba" not in sys.modules
_jit.use_numba()
import pegvib_opt.fake_inner as i
assert type(o.outer).__name__ == "CPUDispatcher", type(o.outer)
assert type(o.inner).__name__ == "CPUDispatcher" and i.inner is o.inner
print(plain, o.outer(1.0))
"""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PEGVIB_OPT_KERNELS")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["4.0", "4.0"]


def test_an_error_in_plain_python_reruns_compiled_and_the_jobs_own_errors_propagate():
    code = """
from pegvib_opt import _jit
from pegvib_opt.errors import ParameterError
def job():
    if _jit.kernel_mode() == "python":
        raise IndexError("index 3 is out of bounds")  # what compiled code does not check
    return "compiled"
assert _jit.run_short(job) == "compiled"
try:
    _jit.run_short(lambda: (_ for _ in ()).throw(ParameterError("x must be > 0 (got -1)")))
except ParameterError as exc:
    print("propagated:", exc)
"""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PEGVIB_OPT_KERNELS")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert "propagated: x must be > 0" in p.stdout
