"""The strategies study end to end on a tiny configuration."""

import json
import math

import pandas as pd
import pytest

from pegvib_opt.errors import ParameterError
from pegvib_opt.workflows.strategies import run

from ..output_checks import assert_outputs_publishable

TINY = {
    "study": {"families": ["spiral", "raster"], "ratios": [3.516], "gaussian_sigma_mm": 2.0},
    "limits": {"capture_bench": {"stop_rule": "capture"}, "paper_bench": {"stop_rule": "paper"}},
    "optuna": {"n_trials": 3, "multi_objective": ""},
    "bench": {"n_trials": [6, 6], "paper_n_trials": 6, "limits": ["capture_bench", "paper_bench"],
              "n_jobs": 1, "t_max_s": 8.0},
    "run": {"n_jobs": 1},
}


@pytest.mark.slow
def test_tiny_study_writes_every_output(tmp_path):
    res = run(TINY, tmp_path, progress=False)
    for f in ("comparison.csv", "reproduction.csv", "bench_summary.csv", "bench_trials.csv",
              "provenance.json", "cdf_capture_bench.png", "best_paths_capture_bench.pdf",
              "p95_vs_ratio_paper_bench.png", "bench_vs_field_capture_bench.png"):
        assert (tmp_path / f).is_file(), f
    df = pd.read_csv(tmp_path / "comparison.csv")
    assert set(df.family) == {"spiral", "raster", "lissajous"}
    assert (df.case == "paper choice").sum() == 1
    fin = df[pd.to_numeric(df.p95_s).apply(math.isfinite)]
    assert (fin.p95_lower_s <= fin.p95_s).all() and (fin.p95_s <= fin.p95_upper_s).all()
    assert (fin.p95_s >= fin.lb_p95_s).all()
    assert df.bench_success.notna().sum() == 5  # 2 families x 2 limit sets + the paper choice
    # one value per cell, no sentinels: parameters as columns, inf as an empty cell + flag
    assert "params" not in df and "param_pitch_mm" in df and "param_spacing_mm" in df
    for stem in ("comparison", "bench_summary", "bench_trials"):
        text = (tmp_path / f"{stem}.csv").read_text()
        assert "inf" not in text.replace("info", ""), stem
    api = res["comparison"]
    for fig in ("p95", "coverage"):
        est = pd.to_numeric(api[f"{fig}_s"])
        assert (df[f"{fig}_covered"].fillna(False).astype(bool)
                == est.apply(math.isfinite)).all()
        assert df.loc[~est.apply(math.isfinite) & est.notna(), f"{fig}_s"].isna().all()
    tr = pd.read_csv(tmp_path / "bench_trials.csv")
    assert tr.loc[~tr.success, "search_time_s"].isna().all()
    assert (tr.loc[tr.success, "search_time_s"] >= 0).all()
    repro = res["reproduction"]
    assert list(repro.columns)[:4] == ["claim", "paper", "ours", "verdict"]
    assert json.loads((tmp_path / "provenance.json").read_text())["study"] == "strategies"
    # issue 22: every tuned design re-checked from its exported samples, verified by an
    # independent search (gap >= 0: the best of both is reported), coverage stated
    opt = df[df.case == "optimised"]
    assert opt.export_limits_ok.astype(bool).all()
    assert (opt.gap_pct.dropna() >= -1e-9).all() and opt.gap_pct.notna().any()
    assert opt.fraction_searched.between(0, 1).all()
    done = opt[opt.p95_covered.fillna(False).astype(bool)]
    assert (done.fraction_searched == 1.0).all()
    designs = json.loads((tmp_path / "best_designs.json").read_text())
    assert {d["family"] for d in designs} == {"spiral", "raster"}
    assert_outputs_publishable(tmp_path)


def test_config_errors_name_the_key(tmp_path):
    with pytest.raises(ParameterError, match="unknown key"):
        run({"study": {"famillies": []}}, tmp_path)
    with pytest.raises(ParameterError, match="limits.x"):
        run({"limits": {"x": {"max_speed": 1}}}, tmp_path)
    with pytest.raises(ParameterError, match="study.objective"):
        run({"study": {"objective": "p99"}}, tmp_path)
