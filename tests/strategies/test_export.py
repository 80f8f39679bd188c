"""export-path (issue 22): the exported trajectory re-read from each file meets every
limit on its own samples; a study folder's names never leave --out."""

import json
import re

import numpy as np
import pytest

from pegvib_opt.cli import main
from pegvib_opt.geometry import PegHole
from pegvib_opt.paths import RobotLimits, Scene, SpiralDesign
from pegvib_opt.paths.export import (
    COLUMNS,
    check_samples,
    export_path,
    limits_from_si,
    read_exported_csv,
)
from pegvib_opt.search.frequency_search import uncertainty_for_ratio

PH = PegHole()
T = PH.tolerance_box()

_SERVO = re.compile(r"p\[(-?[0-9.]+), (-?[0-9.]+), 0, 0, 0, 0\]")


def _recheck_all(folder):
    doc = json.loads((folder / "path.json").read_text())
    lim = limits_from_si(doc["limits"])
    from_json = {k: np.asarray(doc["samples"][k]) for k in COLUMNS}
    from_csv = read_exported_csv(folder / "path.csv")
    for smp in (from_json, from_csv):
        rep = check_samples(smp, lim)
        assert rep.ok, rep.violations()
        assert np.all(np.diff(smp["t_s"]) > 0) and smp["t_s"][0] == 0.0
    for k in COLUMNS:
        np.testing.assert_allclose(from_csv[k], from_json[k], rtol=1e-10, atol=1e-15)
    # the script moves through the same offsets (9 decimals of a metre)
    xy = np.array([[float(a), float(b)] for a, b in _SERVO.findall(
        (folder / "path.script").read_text())])
    assert xy.shape == (from_csv["x_m"].size, 2)
    np.testing.assert_allclose(xy[:, 0], from_csv["x_m"], atol=1e-9)
    np.testing.assert_allclose(xy[:, 1], from_csv["y_m"], atol=1e-9)
    assert doc["stop_rule"]["rule"] == lim.stop_rule
    return doc, lim


@pytest.mark.parametrize("family,params", [
    ("spiral", []), ("raster", ["orientation_rad=1.5707963"]),
    ("lissajous", ["k=1.2", "theta_rad=0.4"]),
])
def test_cli_export_rechecked_from_every_file(tmp_path, capsys, family, params):
    out = tmp_path / family
    argv = ["export-path", "--family", family, "--out", str(out), "--json", "--rate-hz", "250",
            "--trial-s", "12"]
    for p in params:
        argv += ["--param", p]
    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["ok"] is True and printed["rate_hz"] == 250.0
    doc, _ = _recheck_all(out)
    assert doc["samples"]["t_s"][1] == pytest.approx(1 / 250)
    assert sorted(p.name for p in out.iterdir()) == ["path.csv", "path.json", "path.script"]


def test_export_refuses_samples_over_the_limits(tmp_path):
    # a spiral built for a fast robot, exported under a slower robot's limits
    fast = RobotLimits.from_peg_hole(PH, max_accel_m_s2=2.0, max_jerk_m_s3=50.0)
    slow = RobotLimits.from_peg_hole(PH, max_accel_m_s2=0.1, max_jerk_m_s3=1.0)
    path = SpiralDesign(3e-3).build(Scene(uncertainty_for_ratio(3.0, T), T, fast))
    from pegvib_opt.paths import LimitViolation

    with pytest.raises(LimitViolation, match="max_accel_m_s2"):
        export_path(path, slow, tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_from_study_names_stay_inside_out(tmp_path, capsys):
    study = tmp_path / "study"
    study.mkdir()
    lim = RobotLimits.from_peg_hole(PH, name="evil\nend\nsocket_open(\"x\", 1)\n# ../../../etc")
    from pegvib_opt.paths.export import _limits_si

    u = uncertainty_for_ratio(3.516, T)
    entry = {"family": "spiral", "limits": "../../outside\nhalt", "ratio_u_over_t": 3.516,
             "main_ratio": True, "params": {"pitch_m": 2.5e-3, "start_angle_rad": 0.7},
             "p95_s": 3.0, "limits_si": {**_limits_si(lim), "name": lim.name},
             "scene": {"ux1_m": u.ux1_m, "ux2_m": u.ux2_m, "uy1_m": u.uy1_m, "uy2_m": u.uy2_m,
                       "tx_m": T.tx_m, "ty_m": T.ty_m, "trial_s": 20.0}}
    (study / "best_designs.json").write_text(json.dumps([entry]))
    out = tmp_path / "out"
    assert main(["export-path", "--family", "spiral", "--from-study", str(study),
                 "--out", str(out), "--json"]) == 0
    capsys.readouterr()
    doc, lim2 = _recheck_all(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "study"]
    script = (out / "path.script").read_text()
    # every line is a comment, the program's own lines or a servoj: nothing injected
    for line in script.splitlines():
        assert (line.startswith("#") or line.startswith("  servoj(") or line in (
            "def pegvib_search():", "  # teach: jog to the nominal hole position C_t before "
            "starting", "  taught = get_actual_tcp_pose()", "  stopj(2.0)", "end",
            "pegvib_search()")), line
    assert "\n" not in doc["limits"]["name"]
    assert lim2.stop_rule == "paper" and "pitch_m" in doc["meta"]["params"]
    # a study file that is not strict JSON is refused with one line
    (study / "best_designs.json").write_text('[{"family": "spiral", "p95_s": NaN}]')
    assert main(["export-path", "--family", "spiral", "--from-study", str(study),
                 "--out", str(out)]) == 2
    assert "strict JSON" in capsys.readouterr().err


def test_bad_param_is_one_line(tmp_path, capsys):
    assert main(["export-path", "--family", "spiral", "--param", "pitch_m", "--out",
                 str(tmp_path / "o")]) == 2
    assert "--param must be NAME=VALUE" in capsys.readouterr().err
    assert main(["export-path", "--family", "spiral", "--param", "pitch_m=1", "--out",
                 str(tmp_path / "o")]) == 2
    assert "pitch_m must be <=" in capsys.readouterr().err
