"""pegvib-opt search-time: strict JSON, one-line named errors, bounded work."""

import json
import math

import pytest

from pegvib_opt.cli import main


def _run(capsys, *argv):
    rc = main(["search-time", *argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def _no_nan(obj):
    return json.loads(obj, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))


def test_spiral_json_is_strict_and_consistent(capsys):
    rc, out, _ = _run(capsys, "--path", "spiral", "--pitch-mm", "3", "--speed-mm-s", "20",
                      "--json", "--no-bracket")
    assert rc == 0
    d = _no_nan(out)
    assert d["pitch_mm"] == 3.0 and d["speed_mm_s"] == pytest.approx(20.0)
    assert d["p95_s"] >= d["lb_p95_s"] > 0
    assert d["p95_over_bound"] == pytest.approx(d["p95_s"] / d["lb_p95_s"])


def test_not_reached_is_null_with_a_reason(capsys):
    # a raster too short in time to finish: P95 not reached by t_max
    rc, out, _ = _run(capsys, "--path", "raster", "--spacing-mm", "3", "--speed-mm-s", "2",
                      "--t-max-s", "1", "--json", "--no-bracket")
    assert rc == 0
    d = _no_nan(out)
    assert d["p95_s"] is None and d["p95_s_reason"] == "not reached within t_max_s"
    assert d["fraction_engaged"] < 1.0


def test_stop_rule_option_changes_the_design_speed(capsys):
    # the capture rule: (D/√2)/(t_d + 1/f_s) = 3.182/0.23 = 13.83 mm/s; the paper's D/t_d
    # = 4.5/0.19 = 23.68 mm/s (Table 3.1, t_d 0.19 s, 25 Hz)
    speeds = {}
    for rule in ("paper", "capture"):
        rc, out, _ = _run(capsys, "--path", "spiral", "--pitch-mm", "3", "--stop-rule", rule,
                          "--json", "--no-bracket", "--t-max-s", "20")
        assert rc == 0
        d = _no_nan(out)
        assert d["stop_rule"] == rule
        speeds[rule] = d["design_speed_mm_s"]
    assert speeds["paper"] == pytest.approx(4.5 / 0.19 * 1e3 / 1e3, rel=1e-9)
    assert speeds["capture"] < speeds["paper"]


@pytest.mark.parametrize("argv,needle", [
    (["--path", "spiral", "--pitch-mm", "0"], "--pitch-mm: must be in (0, 500] mm"),
    (["--path", "raster", "--spacing-mm", "5"], "--spacing-mm must be <= the footprint width"),
    (["--path", "raster", "--spacing-mm", "3", "--max-speed-mm-s", "0"], "--max-speed-mm-s: must be in (0, 10000] mm/s"),
    (["--path", "spiral", "--pitch-mm", "3", "--stop-delay-s", "-1"], "--stop-delay-s: must be in (0, 10] s"),
    (["--path", "spiral"], "--pitch-mm is required"),
    (["--path", "spiral", "--pitch-mm", "3", "--speed-mm-s", "40"], "exceeds the limit"),
    (["--path", "spiral", "--pitch-mm", "3", "--resolution-mm", "0.001"], "the work budget is 250000 cells"),
    (["--path", "spiral", "--pitch-mm", "3", "--t-max-s", "1e9"], "--t-max-s: must be in (0, 600] s"),
])
def test_bad_input_is_one_line(capsys, argv, needle):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2 and out == ""
    assert needle in err and err.count("\n") == 1


def test_waypoints_csv_and_outside_u(capsys, tmp_path):
    f = tmp_path / "w.csv"
    f.write_text("x_mm,y_mm\n4,4\n-4,4\n-4,-4\n4,-4\n")
    rc, out, _ = _run(capsys, "--path", "waypoints", "--waypoints", str(f), "--json",
                      "--no-bracket")
    assert rc == 0 and math.isfinite(_no_nan(out)["duration_s"])
    f.write_text("x_mm,y_mm\n4,4\n9,0\n")
    rc, _, err = _run(capsys, "--path", "waypoints", "--waypoints", str(f))
    assert rc == 2 and "waypoint 1 = (9, 0) mm must lie in U" in err
