"""The frequency-ratio study, run on a reduced version of the default study file."""

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from pegvib_opt.claims import COLUMNS
from pegvib_opt.config import load_toml
from pegvib_opt.errors import ParameterError
from pegvib_opt.workflows.frequency_ratio import axis, run

from ..output_checks import assert_outputs_publishable

ROOT = Path(__file__).resolve().parents[2]


def reduced_config():
    cfg = load_toml(ROOT / "studies" / "frequency_ratio.toml")
    for m in cfg["maps"].values():
        m["k"] = [m["k"][0], m["k"][1], 0.05]
        m["theta_deg"] = [m["theta_deg"][0], m["theta_deg"][1], 30.0]
    cfg["coverage_map"]["k"] = [1.1, 1.2, 0.05]
    cfg["coverage_map"]["theta_deg"] = [0.0, 60.0, 30.0]
    cfg["ratio"].update({"ratios": [2.5, 3.5], "ratio_step": 0.5, "k": [0.8, 1.3, 0.05]})
    cfg["optuna"].update({"ratios": [3.0], "n_trials": 12, "grid_k_step": 0.1,
                          "grid_theta_step_deg": 45.0})
    cfg["sweep"]["resolution_div"] = 10
    cfg["run"]["n_jobs"] = 1
    return cfg


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("frequency_ratio")
    res = run(reduced_config(), out, progress=False)
    return out, res


def test_outputs_exist_with_units_and_inputs(study):
    out, _ = study
    for stem in ("fig3_8", "fig3_9", "fig3_10", "fig3_11", "fig3_10_coverage", "fig3_12",
                 "fig3_13_paths", "robust_k", "engagement_time_cdf"):
        assert (out / f"{stem}.png").stat().st_size > 1000
        assert (out / f"{stem}.pdf").stat().st_size > 1000
    df = pd.read_csv(out / "fig3_8_map.csv")
    for col in ("ux_half_mm", "tx_mm", "a_mm", "omega_rad_s", "t_max_s", "criterion", "reading",
                "k", "theta_deg", "sweep_time_s", "covered"):
        assert col in df.columns
    assert len(df) == df[["k", "theta_deg"]].drop_duplicates().shape[0]
    assert len(df.query("ux_half_mm == 5.59")) == len(df)  # inputs as given, not 5.590000000000001


def test_outputs_are_publishable(study):
    """No Type 3 font in any PDF, no round-off cell in any CSV (issue 13)."""
    assert_outputs_publishable(study[0])


def test_reproduction_table_covers_chapter_3_numbers(study):
    out, _ = study
    rep = pd.read_csv(out / "reproduction.csv", keep_default_na=False)
    assert tuple(rep.columns) == COLUMNS
    text = " ".join(rep.claim)
    for needle in ("4.5", "3.18", "Example 1 sweep time", "Fig 3.8", "Fig 3.9", "Fig 3.10",
                   "Example 2", "Fig 3.12", "Fig 3.13(a)", "2.92", "1.58", "Eq 3.7", "Eq 3.9"):
        assert needle in text, needle
    assert set(rep.verdict) <= {"reproduced", "close", "differs", "holds", "partly",
                                "contradicted", "reference", "unstable"}
    numeric = rep[rep.rule == "paper_precision"]
    assert len(numeric) >= 8 and (numeric.unit.isin(["mm", "rad/s", "s", ""])).all()
    assert (out / "reproduction.md").read_text().startswith("| claim")
    # every row resting on a grid records the value at the next finer grid (issue 21)
    gridded = rep[rep.claim.str.contains("Fig 3.8|Fig 3.9|Fig 3.10|Example 2|Fig 3.12")]
    assert len(gridded) >= 9
    for s in gridded.sensitivity:
        assert s.startswith("at ") and s.count("; at ") == 1 and "grid" in s, s
    assert (rep[~rep.index.isin(gridded.index)].sensitivity == "no numerical setting").all()
    theta0 = rep[rep.claim.str.contains("θ = 0 gives")].iloc[0]
    assert "tie set" in theta0.reason
    # the paper's 4.71 s is reported beside ours, not replaced by it
    row = rep[rep.claim.str.contains("Example 1 sweep time")].iloc[0]
    assert row.paper == "4.71 s"


def test_provenance(study):
    out, _ = study
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["seeds"]["optuna"] == 20261213
    assert prov["git_commit"] and prov["wall_time_s"] > 0
    assert prov["parameters"]["sweep"]["omega_rad_s"] == 4.0


def test_rerun_resumes_from_cache_and_storage(study):
    out, first = study
    res = run(reduced_config(), out, progress=False)
    # (no wall-time comparison: timings are for benchmarks, not tests, on a shared machine)
    assert any((out / ".cache").rglob("*.npz"))
    pd.testing.assert_frame_equal(res["optuna"], first["optuna"])


def test_unknown_key_is_rejected(tmp_path):
    cfg = reduced_config()
    cfg["sweep"]["omgea_rad_s"] = 4.0
    with pytest.raises(ParameterError, match="omgea_rad_s"):
        run(cfg, tmp_path, progress=False)


def test_an_empty_file_is_the_default_study(tmp_path):
    from pegvib_opt.schemas import study_defaults
    from pegvib_opt.schemas.frequency_ratio import settings

    s = settings({}, tmp_path, False)  # an empty file is the default study, not a skipped one
    assert s.cfg == study_defaults("frequency_ratio")
    assert s.omega == 4.0 and s.reading.label == "centered/uncertainty"
    assert s.cfg["ratio"]["enabled"] and s.cfg["paths"]["enabled"] and s.cfg["optuna"]["ratios"]


def test_axis_spec():
    assert list(axis("k", [1.0, 1.2, 0.1])) == [1.0, 1.1, 1.2]
    with pytest.raises(ParameterError, match="k"):
        axis("k", [1.0, 0.5, 0.1])


def test_cli_single_evaluation_json_and_errors():
    cmd = [sys.executable, "-m", "pegvib_opt.cli", "sweep-time", "--json", "--resolution-mm",
           "0.3", "--t-max-s", "20"]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["paper_covered"] and data["coverage_time_s"] > 0
    for bad in (["--k", "0"], ["--omega-rad-s", "-4"], ["--uncertainty-mm", "nan"],
                ["--t-max-s", "0"], ["--tolerance-mm", "-3"], ["--coverage", "1.5"]):
        r = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "sweep-time", *bad],
                           capture_output=True, text=True, cwd=ROOT)
        assert r.returncode == 2, bad
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    r = subprocess.run([sys.executable, "-m", "pegvib_opt.cli", "vibration-params", "--json"],
                       capture_output=True, text=True, cwd=ROOT)
    assert json.loads(r.stdout)["binding_limit"].startswith("delay")


@pytest.mark.slow
def test_default_study_file_runs_end_to_end(tmp_path):
    """The full default study (what `make study-frequency-ratio` runs)."""
    res = run(load_toml(ROOT / "studies" / "frequency_ratio.toml"), tmp_path, progress=False)
    rep = res["reproduction"]
    assert len(rep) >= 15
    assert (tmp_path / "optuna.journal").exists()
    opt = res["optuna"]
    assert (opt.optuna_time_s >= opt.grid_time_s * 0.5).all()  # real evaluations, not stubs


def test_reproduction_table_rebuilds_from_the_written_tables(study):
    """The table is a pure function of the study's outputs (no rerun needed)."""
    import numpy as np

    from pegvib_opt.geometry import PegHole
    from pegvib_opt.search.analysis import robust_k_study
    from pegvib_opt.search.reproduction import KThetaMap, read_table, reproduction_table

    out, res = study
    cfg = reduced_config()

    def maps_and_robust(suffix):
        maps = {}
        for name in ("fig3_8", "fig3_9", "fig3_10", "fig3_11", "fig3_10_coverage"):
            df = read_table(out / f"{name}_map{suffix}.csv")
            k, th = np.unique(df.k), np.unique(df.theta_deg)
            maps[name] = KThetaMap(k, th, df.sweep_time_s.to_numpy().reshape(k.size, th.size))
        r = read_table(out / f"fig3_12_ratio_map{suffix}.csv")
        ratios, k = np.unique(r.ratio_u_over_t), np.unique(r.k)
        times = r.pivot(index="k", columns="ratio_u_over_t", values="sweep_time_s").to_numpy()
        return maps, robust_k_study(times, k, ratios, cfg["ratio"]["ratios"],
                                    k_range=tuple(cfg["ratio"]["robust_k_range"]))

    maps, robust = maps_and_robust("")
    finer_maps, finer_robust = maps_and_robust("_finer")
    rebuilt = reproduction_table(
        parts=PegHole.from_mm(**cfg["parts"]), reading_label="centered/uncertainty",
        examples=read_table(out / "examples.csv"), maps=maps, robust=robust,
        paths=read_table(out / "fig3_13_paths.csv"), finer_maps=finer_maps,
        finer_robust=finer_robust)
    written = res["reproduction"]
    assert list(rebuilt.claim) == list(written.claim)
    assert list(rebuilt.verdict) == list(written.verdict)
    assert list(rebuilt.ours) == list(written.ours)
    assert list(rebuilt.sensitivity) == list(written.sensitivity)


def test_csvs_have_no_sentinels_lists_or_infinities(study):
    """Not covered / never = an empty cell plus a boolean flag; one value per cell."""
    import numpy as np

    from pegvib_opt.search.reproduction import read_table

    out, _ = study
    for path in sorted(out.glob("*.csv")):
        text = path.read_text()
        assert "inf" not in text.replace("uniform", "").lower(), path.name
        df = pd.read_csv(path)
        for col in [c for c in df.columns if not pd.api.types.is_numeric_dtype(df[c])]:
            assert not df[col].astype(str).str.match(r"^\[.*\]$|^-?\d+(\.\d+)? -?\d").any(), \
                (path.name, col)  # no "[1, 1.5]" or "1.5 2 2.5" cells
    m = pd.read_csv(out / "fig3_8_map.csv")
    assert m.covered.dtype == bool and (~m.covered).any()  # k = 1 is never covered
    assert m.sweep_time_s[~m.covered].isna().all() and m.sweep_time_s[m.covered].notna().all()
    back = read_table(out / "fig3_8_map.csv")
    assert np.isinf(back.sweep_time_s[~back.covered]).all()
    opt = pd.read_csv(out / "optuna.csv")
    assert opt.within_1pct.dtype == bool
    assert opt.trials_to_within_1pct[opt.within_1pct].ge(1).all()
    assert opt.trials_to_within_1pct[~opt.within_1pct].isna().all()
    assert (opt.optuna_time_s.notna() == opt.optuna_covered).all()
    assert (opt.optuna_time_s.dropna() < opt.t_max_s[opt.optuna_covered]).all()  # no 60.0
    rob = pd.read_csv(out / "robust_k.csv")
    assert {"k_min", "k_max", "n_ratios", "ratio_min", "ratio_max", "criterion", "k",
            "regret"} <= set(rob.columns)
    ratios = pd.read_csv(out / "robust_k_ratios.csv").ratio_u_over_t
    assert sorted(ratios) == sorted(reduced_config()["ratio"]["ratios"])
    assert (rob.n_ratios == len(ratios)).all()
    paths = pd.read_csv(out / "fig3_13_paths.csv")
    assert (paths.repeat_time_s.notna() == paths.repeats).all()
