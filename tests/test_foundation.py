"""Foundation: validation messages, config loading, provenance, CLI plumbing."""

import json
import math
import subprocess
import sys

import pytest

from pegvib_opt import ParameterError
from pegvib_opt import _validate as v
from pegvib_opt.cli import main
from pegvib_opt.config import load_toml
from pegvib_opt.runs.provenance import Provenance, write_provenance


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "x", None, True])
def test_positive_rejects_non_finite_and_non_numbers(bad):
    with pytest.raises(ParameterError, match="omega_rad_s"):
        v.positive("omega_rad_s", bad)


@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_positive_rejects_non_positive_with_range(bad):
    with pytest.raises(ParameterError, match=r"omega_rad_s must be > 0"):
        v.positive("omega_rad_s", bad)


def test_in_range_message_names_interval():
    with pytest.raises(ParameterError, match=r"e must be in \[0, 1\]"):
        v.in_range("e", 1.5, 0, 1)
    assert v.in_range("e", 1.0, 0, 1) == 1.0
    with pytest.raises(ParameterError, match=r"\(0, 90\)"):
        v.in_range("alpha_deg", 90, 0, 90, lo_open=True, hi_open=True)


def test_config_missing_and_malformed_file(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        load_toml(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("a = [")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_toml(bad)


def test_provenance_has_commit_version_and_parameters(tmp_path):
    prov = Provenance.stamp("demo", {"k": 1.1}, seeds={"optuna": 7}, wall_time_s=1.5)
    path = write_provenance(tmp_path, prov)
    data = json.loads(path.read_text())
    assert data["parameters"] == {"k": 1.1}
    assert data["seeds"] == {"optuna": 7}
    assert data["package_version"]
    assert data["git_commit"]


def test_cli_help_lists_subcommands(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "pegvib-opt" in capsys.readouterr().out


def test_console_script_runs_without_traceback():
    out = subprocess.run(
        [sys.executable, "-m", "pegvib_opt.cli", "--no-such-flag"], capture_output=True, text=True
    )
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


