"""A user outside the repository (issue 24): a wheel built from this checkout, installed
into a fresh virtual environment, used from an empty folder.

The fresh environment reaches the dependencies already installed for the tests through
a ``.pth`` line naming their site-packages (no network, no second download of 1 GB);
``.pth`` files *inside* that folder are not processed, so this checkout's own editable
install is not visible there. The package itself comes only from the wheel, which the
tests check (``pegvib_opt.__file__`` lies in the fresh environment).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel_env(tmp_path_factory):
    import shutil

    base = tmp_path_factory.mktemp("wheel")
    dist = base / "dist"
    # build from a copy of what the wheel is made of: two test processes building in the
    # checkout itself would share its build/ folder (and leave it behind)
    src = base / "src"
    shutil.copytree(ROOT / "pegvib_opt", src / "pegvib_opt",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc"))
    for f in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / f, src / f)
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(dist), str(src)], capture_output=True, text=True,
                       timeout=600)
    if r.returncode != 0 and "No module named" in r.stderr:  # no setuptools/wheel here
        pytest.skip(f"cannot build a wheel without isolation: {r.stderr[-300:]}")
    assert r.returncode == 0, r.stderr[-3000:]
    (whl,) = dist.glob("pegvib_opt-*.whl")
    env_dir = base / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    py = env_dir / "bin" / "python"
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "_test_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    # --ignore-installed: the dependencies' folder holds this checkout's editable install,
    # which pip would otherwise take as "already satisfied"
    clean = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps",
                        "--no-index", "--ignore-installed", "-q", str(whl)], capture_output=True,
                       text=True, timeout=600, env=clean)
    assert r.returncode == 0, r.stderr[-3000:]
    work = base / "empty"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = str(env_dir / "bin") + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    return {"whl": whl, "py": py, "cwd": work, "env": env}


def _run(w, *cmd, timeout=600):
    return subprocess.run(list(cmd), cwd=w["cwd"], env=w["env"], capture_output=True, text=True,
                          timeout=timeout)


def test_the_wheel_ships_the_configs_style_and_license(wheel_env):
    import zipfile

    names = zipfile.ZipFile(wheel_env["whl"]).namelist()
    for study in ("frequency_ratio", "impact", "placement", "engagement", "strategies", "codesign"):
        assert f"pegvib_opt/configs/{study}.toml" in names, study
    assert "pegvib_opt/styles/pegvib.mplstyle" in names and "pegvib_opt/py.typed" in names
    assert any(n.endswith("licenses/LICENSE") or n.endswith("/LICENSE") for n in names)
    assert not any(n.startswith(("tests/", "studies/", "docs/")) for n in names)


def test_installed_from_the_wheel_it_works_from_an_empty_folder(wheel_env):
    w = wheel_env
    r = _run(w, str(w["py"]), "-c", "import pegvib_opt, sys; print(pegvib_opt.__file__)")
    assert r.returncode == 0, r.stderr
    assert Path(r.stdout.strip()).is_relative_to(w["py"].parent.parent), r.stdout
    r = _run(w, "pegvib-opt", "--help")
    assert r.returncode == 0 and "study-frequency-ratio" in r.stdout
    for cmd in (["pegvib-opt", "init-config", "frequency-ratio", "my.toml"],
                ["pegvib-opt", "check-config", "my.toml"],
                ["pegvib-opt", "sweep-time", "--uncertainty-mm", "5.59", "--omega-rad-s", "4",
                 "--k", "1.1", "--theta-deg", "0", "--json"]):
        r = _run(w, *cmd)
        assert r.returncode == 0, (cmd, r.stderr[-2000:])
    assert (w["cwd"] / "my.toml").is_file()


def _readme_quick_start() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    sec = text[text.index("## Quick start"):]
    block = re.search(r"```bash\n(.*?)```", sec, re.S).group(1)
    return [ln for ln in block.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]


@pytest.mark.slow
def test_the_readme_quick_start_runs_as_written_from_the_wheel(wheel_env, tmp_path):
    lines = _readme_quick_start()
    assert any("study-frequency-ratio" in ln for ln in lines)
    w = {**wheel_env, "cwd": tmp_path}  # an empty folder of its own
    for ln in lines:
        r = _run(w, "bash", "-c", ln, timeout=1800)
        assert r.returncode == 0, (ln, (r.stderr or r.stdout)[-3000:])
    assert (tmp_path / "out" / "manifest.json").is_file() and (tmp_path / "out.html").is_file()
