"""The study-file contract: one schema per study is the single source of defaults; the
shipped files equal them; bad files are one-line errors naming file, key, value and
range, raised before any computation; configs travel (init-config, --set,
effective_config.toml); output-folder faults are clean errors."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from pegvib_opt.config import load_toml
from pegvib_opt.errors import ParameterError
from pegvib_opt.runs._io import check_output_dir
from pegvib_opt.schemas import (
    STUDIES,
    apply_overrides,
    load_study_config,
    packaged_config,
    study_defaults,
)

ROOT = Path(__file__).resolve().parents[1]


def _flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


@pytest.mark.parametrize("study", list(STUDIES))
def test_shipped_file_equals_schema_defaults(study):
    """Issue 7 item 6: the packaged TOML states every default, with the schema's value."""
    raw = {k: v for k, v in _flatten(load_toml(packaged_config(study))).items() if v != {}}
    want = {k: v for k, v in _flatten(study_defaults(study)).items()
            if v is not None and v != {}}
    assert raw == want
    assert load_study_config(study) == study_defaults(study)


@pytest.mark.parametrize("study", list(STUDIES))
def test_studies_folder_copy_equals_packaged_file(study):
    assert load_toml(ROOT / "studies" / f"{study}.toml") == load_toml(packaged_config(study))


@pytest.mark.parametrize("study", list(STUDIES))
def test_empty_file_gets_every_default(study):
    assert load_study_config(study, {}) == study_defaults(study)
    # a missing section is filled, the others kept
    d = study_defaults(study)
    first = next(iter(d))
    assert load_study_config(study, {first: d[first]}) == d


def test_workflow_defaults_come_from_the_schema():
    from pegvib_opt.workflows import engagement, impact, placement

    assert engagement.DEFAULTS == study_defaults("engagement")
    assert impact.DEFAULT_CONFIG == study_defaults("impact")
    assert placement.DEFAULT_CONFIG == study_defaults("placement")


def test_robot_schema_keys_are_the_scara_parameters():
    from pegvib_opt.impact.scara import PARAMETER_NAMES
    from pegvib_opt.schemas.impact import Robot

    assert tuple(Robot.model_fields) == PARAMETER_NAMES


BAD = [  # (study, config, key path in the message, value text in the message)
    ("frequency_ratio", {"sweep": {"omega_rad_s": "4"}}, "sweep.omega_rad_s", "'4'"),
    ("frequency_ratio", {"optuna": {"n_trials": 1.5}}, "optuna.n_trials", "1.5"),
    ("frequency_ratio", {"optuna": {"n_trials": 2.0}}, "optuna.n_trials", "2.0"),
    ("frequency_ratio", {"coverage_map": {"enabled": "no"}}, "coverage_map.enabled", "'no'"),
    ("frequency_ratio", {"ratio": {"enabled": 1}}, "ratio.enabled", "1"),
    ("frequency_ratio", {"sweep": {"t_max_s": float("inf")}}, "sweep.t_max_s", "inf"),
    ("frequency_ratio", {"sweep": {"target_fraction": float("nan")}}, "sweep.target_fraction",
     "nan"),
    ("frequency_ratio", {"optuna": {"seed": -1}}, "optuna.seed", "-1"),
    ("frequency_ratio", {"optuna": {"seed": 2**32}}, "optuna.seed", "4294967296"),
    ("frequency_ratio", {"maps": {"m": {"k": [1.0, 0.5, 0.1]}}}, "maps.m.k", "[1.0, 0.5, 0.1]"),
    ("frequency_ratio", {"maps": {"m": {"zz": 1}}}, "maps.m.zz", "unknown key"),
    ("frequency_ratio", {"sweep": {"omega": 4.0}}, "sweep.omega", "unknown key"),
    ("frequency_ratio", {"swep": {}}, "swep", "unknown key"),
    ("frequency_ratio", {"ratio": {"robust_k_range": [1.5, 1.0]}}, "ratio.robust_k_range",
     "lo < hi"),
    ("engagement", {"bench": {"sample_rate_hz": 1e6}}, "bench.sample_rate_hz", "1000000.0"),
    ("engagement", {"run": {"progress": "yes"}}, "run.progress", "'yes'"),
    ("engagement", {"sweep": {"omega_rad_s": "4"}}, "sweep.omega_rad_s", "eq3.11"),
    ("engagement", {"bench": {"peg_tilt_deg": [0.0]}}, "bench.peg_tilt_deg", "exactly 2"),
    ("engagement", {"monte_carlo": {"batch": 0}}, "monte_carlo.batch", "0"),
    ("impact", {"robot": {"m3_kg": -5.0}}, "robot.m3_kg", "-5.0"),
    ("impact", {"robot": {"m4_kg": 5.0}}, "robot.m4_kg", "unknown key"),
    ("impact", {"grid": {"n": 1000}}, "grid.n", "1000"),
    ("impact", {"nominal": {"alpha_deg": 90}}, "nominal.alpha_deg", "90"),
    ("placement", {"placement": {"objectives": ["weighted"]}}, "placement.objectives",
     "'weighted'"),
    ("placement", {"scenarios": {}}, "scenarios", "at least one"),
    ("placement", {"scenarios": {"a": {"dx_m": "0"}}}, "scenarios.a.dx_m", "'0'"),
]


@pytest.mark.parametrize(("study", "cfg", "key", "value"), BAD)
def test_bad_file_is_one_line_naming_file_key_value_range(study, cfg, key, value):
    with pytest.raises(ParameterError) as ei:
        load_study_config(study, cfg, source="my.toml")
    msg = str(ei.value)
    assert "\n" not in msg
    assert msg.startswith("my.toml: ")
    assert key in msg and value in msg, msg
    assert ("must be" in msg or "unknown key" in msg or "lo < hi" in msg), msg


@pytest.mark.parametrize(("study", "cfg", "needle"), [
    ("frequency_ratio", {"maps": {"m": {"k": [0.5, 1.5, 1e-4], "theta_deg": [0, 180, 0.01]}}},
     "work budget"),
    ("frequency_ratio", {"sweep": {"resolution_div": 1000},
                         "examples": {"example1_half_mm": 50.0}}, "coverage cells"),
    ("engagement", {"bench": {"sample_rate_hz": 1000.0}, "sweep": {"t_max_s": 600.0}},
     "samples per trial"),
    ("placement", {"placement": {"map_n_xy": 401, "n_phi": 3600}}, "work budget"),
])
def test_work_over_budget_is_refused_with_the_estimate(study, cfg, needle):
    with pytest.raises(ParameterError, match=needle) as ei:
        load_study_config(study, cfg)
    assert any(ch.isdigit() for ch in str(ei.value))


@pytest.mark.parametrize(("study", "bad"), [
    ("frequency_ratio", {"optuna": {"n_trials": 1.5}}),
    ("impact", {"claims": {"seed": -1}}),
    ("placement", {"placement": {"check_n_phi": 0}}),
    ("engagement", {"sensitivity": {"omega_scale": [2.0]}}),
])
def test_run_validates_everything_before_any_work(study, bad, tmp_path):
    """Even the last stage's keys (Optuna, sensitivity ...) fail before the first output."""
    import importlib

    run = importlib.import_module(f"pegvib_opt.workflows.{study}").run
    out = tmp_path / "out"
    with pytest.raises(ParameterError):
        run(bad, out, progress=False)
    assert not out.exists() or not any(out.iterdir())


def test_set_overrides_are_typed_and_unique():
    cfg = apply_overrides("frequency_ratio", {}, ["sweep.t_max_s=30", "maps.fig3_8.half_mm=4",
                                                  "sweep.criterion=coverage",
                                                  "ratio.enabled=false"])
    assert cfg["sweep"]["t_max_s"] == 30.0 and cfg["sweep"]["criterion"] == "coverage"
    assert cfg["maps"]["fig3_8"]["half_mm"] == 4.0 and "fig3_9" in cfg["maps"]
    assert cfg["ratio"]["enabled"] is False
    with pytest.raises(ParameterError, match="given twice"):
        apply_overrides("impact", {}, ["robot.m3_kg=8", "robot.m3_kg=9"])
    with pytest.raises(ParameterError, match="sweep.t_max_s"):
        apply_overrides("frequency_ratio", {}, ["sweep.t_max_s=abc"])
    with pytest.raises(ParameterError, match="run.progress"):
        apply_overrides("engagement", {}, ["run.progress=no"])
    with pytest.raises(ParameterError, match="section.key=value"):
        apply_overrides("engagement", {}, ["seed"])


def test_effective_config_round_trips(tmp_path):
    from pegvib_opt.workflows._entry import prepare

    cfg, out = prepare("study-impact", None, ["robot.m3_kg=8", "grid.n=5"], tmp_path / "o")
    eff = out / "effective_config.toml"
    again = load_study_config("impact", eff)
    assert again == cfg and again["robot"] == {"m3_kg": 8.0} and again["grid"]["n"] == 5


def test_output_folder_faults_are_parameter_errors(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    for bad, needle in ((f, "is a file"), (f / "sub", "inside")):
        with pytest.raises(ParameterError, match=needle):
            check_output_dir(bad)
    assert check_output_dir(tmp_path / "a" / "b").is_dir()


def _cli(args, cwd, timeout=120):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "pegvib_opt.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("command", ["study-engagement"])  # all four: test_fuzz_inputs.py
def test_study_output_folder_fault_is_exit_2_one_line(command, tmp_path):
    """Through the real console (a subprocess): one line, exit status 2."""
    (tmp_path / "file").write_text("x")
    r = _cli([command, "--out", "file/out"], tmp_path)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "output folder" in r.stderr


def test_init_and_check_config_work_from_an_empty_folder(tmp_path):
    r = _cli(["init-config", "frequency-ratio", "my.toml"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert load_toml(tmp_path / "my.toml") == load_toml(packaged_config("frequency_ratio"))
    assert _cli(["init-config", "frequency-ratio", "my.toml"], tmp_path).returncode == 2
    r = _cli(["check-config", "my.toml"], tmp_path)
    assert r.returncode == 0 and "valid frequency-ratio" in r.stdout
    (tmp_path / "bad.toml").write_text("[sweep]\nomega_rad_s = \"4\"\n")
    r = _cli(["check-config", "bad.toml", "--study", "frequency-ratio"], tmp_path)
    assert r.returncode == 2 and "bad.toml: sweep.omega_rad_s = '4'" in r.stderr


@pytest.mark.slow
def test_reduced_frequency_ratio_study_runs_from_an_empty_folder(tmp_path):
    """Issue 13 acceptance: init-config then study-frequency-ratio --config, anywhere."""
    assert _cli(["init-config", "frequency-ratio", "my.toml"], tmp_path).returncode == 0
    sets = []
    for name, m in study_defaults("frequency_ratio")["maps"].items():
        sets += [f"--set=maps.{name}.k=[{m['k'][0]}, {m['k'][1]}, 0.1]",
                 f"--set=maps.{name}.theta_deg=[0.0, {m['theta_deg'][1]}, 45.0]"]
    sets += ["--set=coverage_map.k=[1.1, 1.2, 0.1]", "--set=coverage_map.theta_deg=[0.0, 45.0, 45.0]",
             "--set=ratio.ratios=[2.5, 3.5]", "--set=ratio.ratio_step=1.0",
             "--set=ratio.k=[0.8, 1.3, 0.1]", "--set=optuna.ratios=[]",
             "--set=sweep.resolution_div=10", "--set=run.n_jobs=1"]
    r = _cli(["study-frequency-ratio", "--config", "my.toml", "--out", "out", "--no-progress",
              *sets], tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    out = tmp_path / "out"
    assert (out / "reproduction.csv").is_file() and (out / "fig3_8_map.csv").is_file()
    eff = load_study_config("frequency_ratio", out / "effective_config.toml")
    assert eff["optuna"]["ratios"] == [] and eff["sweep"]["resolution_div"] == 10
