"""Engagement workflow: helpers against closed forms, config checking, a small
end-to-end run, seeding independent of n_jobs, and the CLI."""

import json
import math

import pandas as pd
import pytest

from pegvib_opt import ParameterError
from pegvib_opt.cli import main as cli_main
from pegvib_opt.workflows.engagement import (
    build_setup,
    eight_points,
    monte_carlo,
    run,
    wilson_interval,
)

SMALL = {
    "run": {"progress": False, "n_jobs": 1},
    "compliance": {"n_few_seeds": 2},
    "contact_force": {"amplitudes_mm": [4.0, 8.0], "omegas_rad_s": [4.0, 6.0],
                      "duration_s": 8.0},
    "monte_carlo": {"n_trials": 6, "n_ablation_trials": 3, "batch": 3},
    "sensitivity": {"n_trials": 2, "angular_error_max_deg": [0.75], "safety_factor": [0.2],
                    "omega_scale": [0.5]},
}


def test_wilson_interval_closed_forms():
    z = 1.96
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(z * z / (10 + z * z))
    lo, hi = wilson_interval(5, 10)
    assert lo + hi == pytest.approx(1.0)
    lo, hi = wilson_interval(950, 1000)
    assert lo < 0.95 < hi and hi - lo < 0.03


def test_eight_points_numbering():
    p = eight_points(4e-3, 4e-3)
    assert p.shape == (8, 2)
    assert tuple(p[4]) == (4e-3, 4e-3)  # point 5: where the table first heads (+x, +y)
    assert tuple(p[0]) == (-4e-3, -4e-3)
    assert len({tuple(x) for x in p}) == 8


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


def test_monte_carlo_does_not_depend_on_n_jobs():
    s1 = build_setup({"run": {"progress": False, "n_jobs": 1}})
    s2 = build_setup({"run": {"progress": False, "n_jobs": 2}})
    a = monte_carlo(s1, s1.strategy, 6, seed=5, batch=2)
    b = monte_carlo(s2, s2.strategy, 6, seed=5, batch=3)
    pd.testing.assert_frame_equal(a, b)


def test_small_end_to_end_run_writes_the_tables(tmp_path):
    res = run(SMALL, tmp_path)
    rep = pd.read_csv(tmp_path / "reproduction.csv")
    assert list(rep.columns) == ["claim", "paper", "ours", "verdict", "reason"]
    assert (tmp_path / "reproduction.md").is_file()
    # every chapter-4 number of PAPER-GUIDE.md appears in the paper column
    paper = {str(x) for x in rep["paper"]}
    for num in ("4.0", "8.4", "4.71", "42.0", "0.67", "65.0", "115.0", "0.172", "3", "2",
                "280.0"):
        assert num in paper, num
    for key in ("point 3", "point 8", "independent of omega", "Problem 1", "Problem 2"):
        assert rep["claim"].str.contains(key, regex=False).any(), key
    assert set(rep["verdict"]) <= {"reproduced", "differs", "input", "calibrated",
                                   "not reproduced"}
    pts = pd.read_csv(tmp_path / "eight_points.csv")
    assert list(pts["point"]) == list(range(1, 9))
    for i in range(1, 9):
        assert (tmp_path / f"point_{i}_forces.png").is_file()
        assert (tmp_path / f"point_{i}_moments.pdf").is_file()
    cf = pd.read_csv(tmp_path / "contact_force.csv")
    assert len(cf) == 4
    abl = pd.read_csv(tmp_path / "ablation.csv")
    assert set(abl["variant"]) == {"full", "no_move_up", "no_h2_check", "neither"}
    sens = pd.read_csv(tmp_path / "sensitivity.csv")
    assert len(sens) == 2 and sens["omega_rad_s"].iloc[1] == pytest.approx(
        0.5 * sens["omega_rad_s"].iloc[0])
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert prov["parameters"]["derived"]["c33_identified_m_per_n"] > 0
    # F_z,s is the largest sensed peak-to-valley at the study amplitude (4 mm), not 8 mm
    assert prov["parameters"]["derived"]["f_zs_n"] == pytest.approx(
        cf.loc[cf["amplitude_mm"] == 4.0, "ptv_fz_n"].max())
    assert res["monte_carlo"]["n_trials"] == 6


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
