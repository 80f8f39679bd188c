"""Studies and CLI of the impact area: small but complete runs."""

import json
import math

import pandas as pd
import pytest

from pegvib_opt.claims import COLUMNS
from pegvib_opt.cli import main as cli_main
from pegvib_opt.errors import ParameterError
from pegvib_opt.workflows import impact as wi
from pegvib_opt.workflows import placement as wp

from ..output_checks import assert_outputs_publishable


@pytest.mark.slow
def test_impact_study_small_run(tmp_path):
    res = wi.run({"grid": {"n": 5}, "claims": {"n_random": 20}, "model": {"compare_laws": False}}, tmp_path,
                 progress=False)
    for stem in wi.FIGURES:
        assert (tmp_path / f"{stem}.csv").is_file()
    for num in range(9, 27):
        kind = "Pn" if num % 2 else "gamma"
        assert (tmp_path / f"fig2_{num:02d}_{kind}.png").is_file()
        assert (tmp_path / f"fig2_{num:02d}_{kind}.pdf").is_file()
    claims = pd.read_csv(tmp_path / "claims.csv")
    assert tuple(claims.columns) == COLUMNS
    assert len(claims) == 15 and (tmp_path / "claims.md").is_file() and (tmp_path / "provenance.json").is_file()
    v = dict(zip(claims.claim, claims.verdict, strict=False))
    # analytic facts of the model (Pn ∝ 1+e, ∝ ḋ3; θ1, d3, a3 do not enter): these must hold
    assert v["Pn is linear in e"] == "holds"
    assert v["Pn is linear in the insertion speed"] == "holds"
    assert v["θ1, d3 and θ̇4 affect neither Pn nor γ"] == "holds"
    assert all(any(ch.isdigit() for ch in ev) for ev in claims.reason)
    # rows resting on the random configurations: the verdict at 20 and at 10 of them
    rnd = claims[claims.sensitivity.str.startswith("at 20 random configurations")]
    assert len(rnd) >= 9 and rnd.sensitivity.str.contains("at 10 random configurations").all()
    assert (claims.sensitivity[:4] == "no numerical setting").all()
    df = res["grids"]["fig2_09_10"]
    e1 = df[(df.e == 1.0)].sort_values("alpha_deg").Pn_Ns.to_numpy()
    e0 = df[(df.e == 0.0)].sort_values("alpha_deg").Pn_Ns.to_numpy()
    assert e1 == pytest.approx(2 * e0, rel=1e-12)
    assert_outputs_publishable(tmp_path)


def test_impact_study_rejects_unknown_keys(tmp_path):
    with pytest.raises(ParameterError, match="unknown key"):
        wi.run({"nominal": {"thetaX_deg": 1.0}}, tmp_path, progress=False)
    with pytest.raises(ParameterError, match="unknown key 'robot.m9_kg'"):
        wi.run({"robot": {"m9_kg": 1.0}}, tmp_path, progress=False)
    with pytest.raises(ParameterError, match="ranges.e"):
        wi.run({"ranges": {"e": [1.0, 0.0]}}, tmp_path, progress=False)


@pytest.mark.slow
def test_placement_study_small_run(tmp_path):
    cfg = {"configuration": {"grid_n": 7, "n_starts": 2, "pareto_points": 3},
           "placement": {"n_phi": 8, "n_starts": 2, "map_n_xy": 9, "map_n_theta4": 6, "check_n_phi": 36}}
    res = wp.run(cfg, tmp_path, progress=False)
    assert res["configuration"].nlp_no_worse_than_grid.all()
    assert res["placement"].nlp_no_worse_than_grid.all()
    for f in ("configuration_optima.csv", "pareto_front.csv", "pareto_front.png", "placement_optima.csv",
              "placement_map_on_axis_Pn.png", "placement_map_offset_30mm_gamma.pdf", "provenance.json",
              "placement_law_comparison.csv"):
        assert (tmp_path / f).is_file(), f
    laws = res["placement_laws"]  # both laws side by side, each checked by a different search
    assert len(laws) == 4 and (laws.stronge_check_gap <= 1e-6 * laws.stronge_worst).all()
    assert (laws.stronge_worst <= laws.paper_optimum_under_stronge * (1 + 1e-9)).all()
    assert_outputs_publishable(tmp_path)


def test_cli_impact_json_and_errors(capsys):
    assert cli_main(["impact", "--json", "--alpha-deg", "30", "--e", "0.5", "--mu", "0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["vn_post_m_s"] == pytest.approx(-0.5 * out["vn_pre_m_s"])
    assert out["vn_pre_m_s"] == pytest.approx(0.05 * math.cos(math.radians(30)))
    assert cli_main(["impact", "--gradient", "--set", "m3_kg=7"]) == 0
    assert "dPn_Ns_dm3_kg" in capsys.readouterr().out
    for argv, word in ((["impact", "--e", "2"], "restitution"), (["impact", "--theta2-deg", "180"], "theta2"),
                       (["impact", "--alpha-deg", "0"], "alpha"), (["impact", "--set", "m3_kg=-1"], "m3_kg"),
                       (["impact", "--mu", "-1"], "mu"), (["impact", "--set", "m3_kg"], "NAME=VALUE")):
        assert cli_main(argv) == 2
        err = capsys.readouterr().err
        assert word in err and "Traceback" not in err and err.count("\n") == 1


def test_cli_impact_energy_gain_needs_the_opt_in(capsys):
    gain = ["impact", "--mu", "1", "--alpha-deg", "5"]  # flat chamfer, strong friction: +15 % energy
    assert cli_main(gain) == 2
    err = capsys.readouterr().err
    assert "kinetic energy gain" in err and "--allow-energy-gain" in err and err.count("\n") == 1
    assert cli_main([*gain, "--allow-energy-gain", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["energy_gain"] is True and out["kinetic_energy_post_J"] > out["kinetic_energy_pre_J"]
    assert cli_main(["impact", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["energy_gain"] is False


@pytest.mark.slow
def test_impact_study_writes_both_laws_and_the_comparison(tmp_path):
    res = wi.run({"grid": {"n": 5}, "claims": {"n_random": 20},
                  "comparison": {"n_radius": 9, "n_phi": 8, "n_check": 16}}, tmp_path, progress=False)
    for sub in (tmp_path, tmp_path / "stronge"):
        for stem in wi.FIGURES:
            assert (sub / f"{stem}.csv").is_file()
        assert (sub / "fig2_09_Pn.png").is_file() and (sub / "claims.csv").is_file()
    # Stronge's law never adds energy: no marked point anywhere in its sweeps
    for stem in wi.FIGURES:
        assert not pd.read_csv(tmp_path / "stronge" / f"{stem}.csv").energy_gain.any()
    cmp_ = pd.read_csv(tmp_path / "law_comparison.csv")
    assert set(cmp_.kind) == {"claim", "nominal", "placement"}
    claims = cmp_[cmp_.kind == "claim"]
    assert len(claims) == 15
    energy = claims[claims["item"].str.startswith("(model check")].iloc[0]
    assert energy.stronge == "holds" and energy.paper != "holds"
    assert (tmp_path / "law_comparison.md").is_file()
    assert res["law_comparison"] is not None
    assert_outputs_publishable(tmp_path)
