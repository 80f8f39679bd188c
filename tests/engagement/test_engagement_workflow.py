"""Engagement workflow: helpers against closed forms, config checking, a small
end-to-end run, seeding independent of n_jobs, and the CLI."""

import json
import math

import pandas as pd
import pytest

from pegvib_opt import ParameterError
from pegvib_opt.claims import COLUMNS
from pegvib_opt.cli import main as cli_main
from pegvib_opt.workflows.engagement import build_setup, run

from ..output_checks import assert_outputs_publishable

SMALL = {
    "run": {"progress": False, "n_jobs": 1},
    "compliance": {"n_few_seeds": 2},
    "contact_force": {"amplitudes_mm": [4.0, 8.0], "omegas_rad_s": [4.0, 6.0],
                      "duration_s": 8.0},
    "monte_carlo": {"n_trials": 6, "n_ablation_trials": 3, "batch": 3},
    "sensitivity": {"n_trials": 2, "angular_error_max_deg": [0.75], "safety_factor": [0.2],
                    "omega_scale": [0.5]},
    "readings": {"n_trials": 2, "zero_force_n": [5.0]},
    "convergence": {"n_trials": 3, "step_fractions": [1.0, 0.5]},
    "engines": {"n_trials": 1, "n_points": 1, "sweep_duration_s": 0.5,
                "approach_offsets_mm": [1.0]},
}


def test_setup_derives_paper_parameters():
    s = build_setup({})
    assert s.a_m == pytest.approx(4e-3, abs=2e-6)
    assert s.path.omega_rad_s == pytest.approx(3.98, abs=0.01)  # Eq 3.7 binds
    assert s.strategy.h2_m == pytest.approx(25.3e-3 * math.sin(math.radians(1)))


def test_config_rejects_unknown_keys_and_bad_values():
    with pytest.raises(ParameterError, match="typo"):
        build_setup({"bench": {"typo": 1}})
    with pytest.raises(ParameterError, match="sample_rate_hz = 0: must be a number in"):
        build_setup({"bench": {"sample_rate_hz": 0}})
    with pytest.raises(ParameterError, match="stop_delay_s = -1: must be a number in"):
        build_setup({"bench": {"stop_delay_s": -1}})


def test_small_end_to_end_run_writes_the_tables(tmp_path):
    res = run(SMALL, tmp_path)
    eng = pd.read_csv(tmp_path / "engines.csv")  # issue 19.4: both engines, one row each
    assert list(eng.columns[:6]) == ["scenario", "quantity", "unit", "ours", "mujoco",
                                     "rel_diff"] and (tmp_path / "engines.png").is_file()
    rep = pd.read_csv(tmp_path / "reproduction.csv")
    assert tuple(rep.columns) == COLUMNS
    assert (tmp_path / "reproduction.md").is_file()
    # every chapter-4 number of PAPER-GUIDE.md appears in the paper column
    paper = set(rep["paper_value"].dropna())
    for num in (4.0, 8.4, 4.71, 42.0, 0.67, 65.0, 115.0, 0.172, 3, 2, 280.0):
        assert num in paper, num
    for key in ("point 3", "point 8", "independent of omega", "Problem 1", "Problem 2"):
        assert rep["claim"].str.contains(key, regex=False).any(), key
    assert set(rep["verdict"]) <= {"reproduced", "close", "differs", "holds", "partly",
                                   "contradicted", "input", "model", "unstable"}
    # the Monte Carlo rows record their trial count and the value from half the trials
    mc = rep[rep["sensitivity"].str.startswith("at Monte Carlo n =")]
    assert len(mc) == 2 and mc["sensitivity"].str.count("Monte Carlo n =").eq(2).all()
    pts = pd.read_csv(tmp_path / "eight_points.csv")
    assert list(pts["point"]) == list(range(1, 9))
    for i in range(1, 9):
        assert (tmp_path / f"point_{i}_forces.png").is_file()
        assert (tmp_path / f"point_{i}_moments.pdf").is_file()
    cf = pd.read_csv(tmp_path / "contact_force.csv")
    assert len(cf) == 4
    abl = pd.read_csv(tmp_path / "ablation.csv")
    assert set(abl["variant"]) == {"full", "no_move_up", "no_h2_check", "neither",
                                   "full_mount_c33"}
    # both Eq 4.3 compliances are in the study, on the same seeds
    eff = abl.set_index("variant")["c33_eq4_3_m_per_N"]
    assert eff["full"] != eff["full_mount_c33"]
    assert (tmp_path / "press_test.csv").is_file()
    bands = pd.read_csv(tmp_path / "prediction_bands.csv")
    assert set(bands["parameter"]) == {"nominal", "friction_coefficient", "center_height_mm",
                                       "slope_scale"}
    assert set(bands["unit"].fillna("")) == {"", "1", "mm"}
    assert (bands.loc[bands["parameter"] == "center_height_mm", "unit"] == "mm").all()
    _check_units_and_cells(tmp_path)
    assert_outputs_publishable(tmp_path)  # no Type 3 fonts, no round-off digits
    # rows restating an input or a modelling choice are labelled so
    by = rep.set_index("claim")["verdict"]
    assert by["h_t limit (280/42)*0.1 mm"] == "input"
    assert by["point 5 search time (s)"] == "model"
    assert by["peak-to-valley fz independent of omega (4, 5, 6 rad/s): spread (N)"] == "model"
    sens = pd.read_csv(tmp_path / "sensitivity.csv")
    assert len(sens) == 2 and sens["omega_rad_s"].iloc[1] == pytest.approx(
        0.5 * sens["omega_rad_s"].iloc[0])
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert prov["parameters"]["derived"]["c33_identified_m_per_N"] > 0
    der = prov["parameters"]["derived"]
    assert der["eq4_3_compliance_m_per_N"] == der["c_effective_m_per_N"]
    # F_z,s is the largest sensed peak-to-valley at the study amplitude (4 mm), not 8 mm
    assert prov["parameters"]["derived"]["f_zs_n"] == pytest.approx(
        cf.loc[cf["amplitude_mm"] == 4.0, "ptv_fz_n"].max())
    assert res["monte_carlo"]["n_trials"] == 6
    # every reading of Step 9 side by side, the default one marked
    rd = pd.read_csv(tmp_path / "readings.csv")
    assert set(rd["step9_return"]) == {"literal", "stop_height"}
    assert rd.loc[rd["default"], "step9_return"].tolist() == ["stop_height"]
    assert rd["points_engaged"].between(0, 8).all() and "agrees_with_paper" in rd
    # the headline at the default step and at half of it, same seeds
    cv = pd.read_csv(tmp_path / "convergence.csv")
    assert cv["max_step_ms"].tolist() == [20.0, 10.0]
    assert cv.loc[1, "d_success_pp"] == 0.0
    assert (tmp_path / "convergence.png").is_file()


def _check_units_and_cells(out):
    """Unit suffixes that cannot be misread (N·m is ``_Nm``, never ``_nm``), a unit
    column where a table mixes units, and one value per cell."""
    for f in sorted(out.glob("*.csv")):
        df = pd.read_csv(f)
        bad = [c for c in df.columns if c.endswith("_nm") or "_per_n" in c or "_n_per" in c]
        assert not bad, (f.name, bad)
        for c in (c for c in df.columns if not pd.api.types.is_numeric_dtype(df[c])):
            assert not df[c].dropna().astype(str).str.match(r"^\s*[\[(]").any(), (f.name, c)
    hist = pd.read_csv(out / "point_histories.csv")
    assert list(hist.columns) == ["point", "t_s", "fx_n", "fy_n", "fz_n", "mx_Nm", "my_Nm",
                                  "mz_Nm"]
    comp = pd.read_csv(out / "compliance.csv").set_index(["row", "col"])["unit"]
    assert len(comp) == 21  # the upper triangle of the symmetric 6x6 C
    assert comp["fx", "fz"] == "m/N" and comp["fy", "mx"] == "rad/N"
    assert comp["mx", "mz"] == "rad/(N·m)" and comp["mz", "mz"] == "rad/(N·m)"
    setup = pd.read_csv(out / "setup.csv")
    suffix = {"_N_per_0p1mm": "N/(0.1 mm)", "_N_per_mm": "N/mm", "_m_per_N": "m/N",
              "_mm": "mm", "_rad_s": "rad/s", "_deg": "deg", "_n": "N"}  # compounds first
    for q, u in zip(setup["quantity"], setup["unit"], strict=True):
        for suf, unit in suffix.items():
            if q.endswith(suf):
                assert u == unit, (q, u)
                break
        else:
            if q.endswith("_s"):
                assert u == "s", (q, u)


def test_cli_engage_json_and_bad_input(capsys):
    assert cli_main(["engage", "--x-mm", "4", "--y-mm", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["outcome"] == "engaged" and out["n_search_movements"] == 1
    assert cli_main(["engage", "--sample-rate-hz", "0"]) == 2
    err = capsys.readouterr().err
    assert "--sample-rate-hz: must be in [1, 1000]" in err and len(err.strip().splitlines()) == 1
    assert cli_main(["engage", "--delay-s", "nan"]) == 2


def test_cli_study_engagement_bad_config_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[bench]\nsample_rate_hz = -25.0\n")
    assert cli_main(["study-engagement", "--config", str(bad), "--out",
                     str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "sample_rate_hz = -25.0: must be a number in" in err and len(err.splitlines()) == 1
