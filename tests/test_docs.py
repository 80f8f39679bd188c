"""The documentation site (issue 24): `make docs` builds with no warning, and the API
page documents exactly the public names of the package."""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytest.importorskip("mkdocs")
pytest.importorskip("mkdocstrings")


def _hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "_hooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_api_page_lists_every_public_name_and_no_other():
    import pegvib_opt

    table = _hooks().public_table()
    listed = [n for names in table.values() for n in names]
    assert len(listed) == len(set(listed))
    assert set(listed) == set(pegvib_opt.__all__) - {"__version__"}


@pytest.fixture(scope="module")
def built_site(tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                        str(site)], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=240)
    return r, site


def test_docs_build_with_no_warning(built_site):
    r, site = built_site
    log = r.stdout + r.stderr
    assert r.returncode == 0, log[-3000:]
    assert "WARNING" not in log, log[-3000:]
    assert (site / "index.html").is_file()


def test_api_page_has_a_documented_entry_per_public_name(built_site):
    import pegvib_opt

    r, site = built_site
    assert r.returncode == 0
    html = (site / "api" / "index.html").read_text(encoding="utf-8")
    table = _hooks().public_table()
    for module, names in table.items():
        for n in names:
            assert f'id="pegvib_opt.{module}.{n}"' in html, (module, n)
    assert len(table) and len(pegvib_opt.__all__) > 50
