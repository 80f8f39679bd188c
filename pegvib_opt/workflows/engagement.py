"""Workflow of ``make study-engagement``: paper chapter 4 on the simulated bench.

Steps (each writes tidy CSV with units in column names, figures as PNG + PDF):

1. Vibration parameters of the experiment (4.5): A = B from Eq 3.3 with the
   11.18 mm uncertainty square, ω from Eq 3.11, predicted sweep time from
   :func:`pegvib_opt.search.sweep.paper_sweep_time` → ``setup.csv``.
2. Compliance identification (cvxpy) from a noisy bench record (the mount's c33,
   the alternative in Eq 4.3); few-data comparison PSD vs symmetric-only →
   ``compliance.csv``, ``compliance_few_data.csv``; press tests into the flat surface
   give the effective compliance used in Eq 4.3 → ``press_test.csv``.
3. Contact force against amplitude and ω at 0.2 mm depth (Figs 4.13–4.18) →
   ``contact_force.csv``, ``contact_force.png``; the measured peak-to-valley at the
   study amplitude becomes F_z,s (as in the paper).
4. The 8 initial contact points (Fig 4.6 analogue) with the full strategy →
   ``eight_points.csv``/``.md``, ``points.png``, ``point_<i>_forces.png`` and
   ``point_<i>_moments.png`` (Figs 4.7–4.12, A.1–A.10), ``point_histories.csv``;
   bands of the predictions over μ, compliance-centre height and surface slope →
   ``prediction_bands.csv``.
5. Ablations (no move-up, no h2 check, neither, mount c33 in Eq 4.3) on the 8 points
   and a Monte Carlo
   → ``ablation.csv``/``.md``, ``ablation_points.csv``, ``ablation.png``.
6. Monte Carlo of the full strategy (offsets uniform in U, sensor noise, joblib) →
   ``monte_carlo_trials.csv``, ``monte_carlo_summary.csv``/``.md``,
   ``monte_carlo_search_time.png``, ``monte_carlo_offsets.png``.
6b. Every reading of Fig 4.4 (Step 9's return point x the zero-force threshold) on
   the 8 points and a Monte Carlo, same seeds → ``readings.csv``/``.md``; the
   headline Monte Carlo at fractions of the physics step → ``convergence.csv``/``.md``,
   ``convergence.png``.
7. Sensitivity of the full strategy to the unstated choices (γ_max behind h2, the
   safety factor s) and to ω below the Eq 3.11 value → ``sensitivity.csv``/``.md``.
7b. The bench on both engines, ours and MuJoCo (``[engines]``, issue 19.4): press test,
   approach onto the chamfer, contact-force sweep, the 8 points and a Monte Carlo on
   the same seeds → ``engines.csv``/``.md``, ``engines.png``.
8. ``reproduction.csv``/``.md`` and ``provenance.json``.

Units in the TOML file: mm, N, s, rad/s, degrees (converted to SI here).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._figures import new_figure, save_figure
from .._tables import write_csv
from ..claims import with_sensitivity
from ..engagement import experiments as ex
from ..engagement import plots
from ..engagement.experiments import PAPER, eight_points, monte_carlo, summarise, wilson_interval
from ..engagement.reproduction import reproduction_table
from ..runs.provenance import Provenance, write_provenance
from ..schemas import study_defaults
from ..schemas.engagement import EngagementSettings, settings
from ..search.sweep import PaperReading
from ..units import MM as _MM

#: the settings object's old name (``workflows/_engagement_setup.Setup`` before issue 18)
Setup = EngagementSettings

__all__ = [
    "run",
    "main",
    "DEFAULTS",
    "Setup",
    "build_setup",
    "eight_points",
    "wilson_interval",
    "monte_carlo",
    "summarise",
]


#: Every key of the study file with its default (from the schema, pegvib_opt/schemas/).
DEFAULTS: dict[str, dict[str, Any]] = study_defaults("engagement")


_OUTCOME_WORDS = {"engaged": "engaged after {t:.2f} s of search",
                  "false_insert": "false insertion after {t:.2f} s of search",
                  "shutdown": "robot shutdown",
                  "timeout": "timeout after {tmax:g} s of table motion"}


def _write_contact_force(cf: pd.DataFrame, recs: dict, depth_mm: float, out: Path) -> None:
    axes = plots.plot_contact_force_grid(
        recs, dict.fromkeys(cf["amplitude_mm"]), dict.fromkeys(cf["omega_rad_s"]),
        title=f"Sensed force during an open-loop sweep with the peg held {depth_mm:g} mm "
              f"below first contact (cf. Figs 4.13-4.18)")
    save_figure(axes[0][0].figure, out, "contact_force")
    write_csv(cf, out, "contact_force", markdown=True)


def _write_points(s: Setup, pts_df: pd.DataFrame, pts_res: list, out: Path) -> None:
    write_csv(pts_df, out, "eight_points", markdown=True)
    held = (f"full strategy, A = B = {s.a_m / _MM:.2f} mm, ω = {s.path.omega_rad_s:.2f} rad/s "
            f"(cf. Figs 4.7-4.12, A.1-A.10)")
    for i, (r, (x, y)) in enumerate(zip(pts_res, s.points_m() / _MM, strict=True), 1):
        what = _OUTCOME_WORDS[r.outcome].format(t=r.search_time_s, tmax=s.t_max_s)
        for kind, plot in (("forces", plots.plot_forces), ("moments", plots.plot_moments)):
            fig, ax = new_figure(width="two", aspect=0.38)
            plot(r.samples, events=r.event_log, ax=ax,
                 title=f"Sensed {kind} from start point {i} ({x:+.2f}, {y:+.2f}) mm: {what}\n"
                       f"{held}")
            save_figure(fig, out, f"point_{i}_{kind}")
    write_csv(ex.trial_histories(pts_res), out, "point_histories")
    write_csv(ex.trial_events(pts_res), out, "point_events")
    fig, ax = new_figure(aspect=1.2)
    tt = np.linspace(0.0, 2 * math.pi * 10 / s.path.omega_rad_s, 4000)
    cx, cy = s.path.position(tt)
    plots.plot_points(s.points_m() / _MM, path_xy_mm=np.column_stack([cx, cy]) / _MM,
                      uncertainty_half_mm=s.uncertainty.ux2_m / _MM,
                      capture_radius_mm=s.bench_params.capture_radius_m / _MM, ax=ax,
                      title=f"The 8 start points (cf. Fig 4.6) and 10 periods of\nthe "
                            f"sweep path, A = B = {s.a_m / _MM:.2f} mm, k = {s.path.k:g}")
    save_figure(fig, out, "points")


def _summary(mcdf: pd.DataFrame, pred: float) -> dict[str, Any]:
    """The Monte Carlo summary with the share of searches below the predicted time."""
    summ = summarise(mcdf, "full")
    summ["predicted_sweep_time_s"] = pred
    summ["fraction_search_below_predicted"] = float(
        (mcdf["success"] & (mcdf["search_time_s"] <= pred)).mean())
    return summ


def _write_monte_carlo(s: Setup, mcdf: pd.DataFrame, pred: float, out: Path) -> None:
    n, ok = len(mcdf), mcdf["success"]
    fig, ax = new_figure()
    plots.plot_search_times(mcdf.loc[ok, "search_time_s"].to_numpy(), predicted_s=pred,
                            paper_s=PAPER["sweep_time_s"], ax=ax,
                            title=f"Search time of the {int(ok.sum())} successful trials of "
                                  f"{n}\n(full strategy, random starts in U, "
                                  f"ω = {s.path.omega_rad_s:.2f} rad/s)")
    save_figure(fig, out, "monte_carlo_search_time")
    fig, ax = new_figure(aspect=1.25)
    plots.plot_offsets(mcdf, uncertainty_half_mm=s.uncertainty.ux2_m / _MM, ax=ax,
                       title=f"Outcome of {n} trials of the full strategy\nby start offset "
                             f"in U (black square)")
    save_figure(fig, out, "monte_carlo_offsets")


def run(config: Mapping[str, Any], out_dir: str | Path, *,
        progress: bool | None = None) -> dict[str, Any]:
    """Run the whole study; return the main tables and the wall time.
    ``progress`` (when given) overrides ``[run] progress``. (About 100 lines: the
    study's steps in order, each a library call followed by its tables/figures; each
    step a section of the study's progress display and log.)"""
    from ..runs import log

    t0 = time.perf_counter()
    s = settings(config, progress=progress)  # the schema's typed settings (frozen)
    cfg = s.cfg
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    log.plan(["compliance", "press test", "contact force", "eight points", "prediction bands",
              "ablation", "monte carlo", "readings", "convergence", "sensitivity",
              "engines", "reproduction"])
    log.stage("compliance")
    predicted = ex.predicted_sweep_times(s.path, s.tolerance, s.uncertainty)
    pred = predicted["at_omega"]

    comp = ex.compliance_identification(s.bench, n_records=s.compliance_n_records, n_few=s.compliance_n_few,
                                        n_few_seeds=s.compliance_n_few_seeds, seed=s.seed)
    write_csv(comp["table"], out, "compliance")
    write_csv(comp["few"], out, "compliance_few_data")
    c33_id = comp["estimate"].c33_m_per_n
    log.stage("press test")
    press = ex.effective_compliance(
        s.bench, offset_m=s.press_offset_m,
        depths_m=s.press_depths_m, seed=s.seed)
    write_csv(press["table"], out, "press_test")
    log.stage("contact force")
    cf, recs = ex.contact_force_experiment(
        s.bench, s.contact_amplitudes_mm, s.contact_omegas_rad_s, k=s.path.k,
        theta_rad=s.path.theta_rad, depth_mm=s.contact_depth_mm, duration_s=s.contact_duration_s,
        seed=s.seed)
    _write_contact_force(cf, recs, s.contact_depth_mm, out)
    strategy, fzs = s.strategy_for(cf, press["compliance_m_per_n"], c33_id)
    write_csv(ex.setup_table(s.a_m, s.b_m, s.limits, s.path, predicted, s.bench_params,
                             strategy), out, "setup", markdown=True)

    log.stage("eight points")
    pts_df, pts_res = ex.run_points(s.bench, s.path, strategy, s.points_m(), seed=s.seed,
                                    t_max_s=s.t_max_s, predicted_s=pred, label="full")
    _write_points(s, pts_df, pts_res, out)
    log.stage("prediction bands")
    bands = ex.prediction_bands(
        s.bench_params, s.path, strategy, tuple(s.points_m()[4]), amplitude_m=8.0 * _MM,
        depth_m=s.contact_depth_m, duration_s=s.contact_duration_s, seed=s.seed,
        friction_coefficient=s.bands_friction_coefficients,
        center_height_m=s.bands_center_heights_m,
        slope_scale=s.bands_slope_scales)
    write_csv(bands, out, "prediction_bands", markdown=True)

    mca = {**s.mc_args(), "cache_dir": Path(out) / ".cache"}  # chunks survive a kill
    log.stage("ablation")
    n_abl = s.n_ablation_trials
    alt = c33_id if s.c33_is_effective else None
    abl, abl_pts = ex.ablations(s.bench_params, s.path, strategy, s.points_m(), seed=s.seed,
                                n_trials=n_abl, predicted_s=pred, mount_c33_m_per_n=alt,
                                **mca)
    write_csv(abl, out, "ablation", markdown=True)
    write_csv(abl_pts, out, "ablation_points", markdown=True)
    fig, ax = new_figure(width="two", aspect=0.36)
    plots.plot_outcomes(abl, ax=ax, title=f"Outcome of {n_abl} random starts in U per "
                        f"strategy variant (both Eq 4.3 compliances on the same starts)")
    save_figure(fig, out, "ablation")

    log.stage("monte carlo")
    mcdf = monte_carlo(s.bench_params, s.path, strategy, n_trials=s.mc_n_trials, seed=s.seed,
                       desc="monte carlo", **mca)
    write_csv(mcdf, out, "monte_carlo_trials")
    summ = _summary(mcdf, pred)
    write_csv(pd.DataFrame([summ]), out, "monte_carlo_summary", markdown=True)
    _write_monte_carlo(s, mcdf, pred, out)

    log.stage("readings")
    from ..engagement.strategy import STEP9_RETURNS
    read = ex.readings(s.bench_params, s.path, strategy, s.points_m(),
                       step9_returns=STEP9_RETURNS, zero_force_n=s.readings_zero_force_n,
                       n_trials=s.readings_n_trials, seed=s.seed, predicted_s=pred,
                       force_limit_paper_n=s.bench_params.shutdown_force_n, **mca)
    write_csv(read, out, "readings", markdown=True)
    log.stage("convergence")
    conv = ex.convergence(s.bench_params, s.path, strategy,
                          step_fractions=s.convergence_step_fractions, n_trials=s.convergence_n_trials,
                          seed=s.seed, **mca)
    if s.convergence_converged_n_trials > 0 and s.bench_params.contact_model != "converged":
        conv = pd.concat([conv, ex.convergence(
            s.bench_params.replace(contact_model="converged"), s.path, strategy,
            step_fractions=s.convergence_step_fractions, n_trials=s.convergence_converged_n_trials,
            seed=s.seed, **mca)], ignore_index=True)
    write_csv(conv, out, "convergence", markdown=True)
    fig, ax = new_figure()
    plots.plot_convergence(conv[conv["contact_model"] == s.bench_params.contact_model],
                           ax=ax, title=f"Success of {s.convergence_n_trials} random starts\n"
                           f"against the physics step\n(same seeds; reading "
                           f"{strategy.step9_return})")
    save_figure(fig, out, "convergence")

    log.stage("sensitivity")
    sens = ex.sensitivity_grid(
        s.bench_params, s.path, strategy, n_trials=s.sensitivity_n_trials, seed=s.seed + 200,
        angular_error_max_deg=s.sensitivity_angular_error_max_deg,
        safety_factor=s.sensitivity_safety_factors, omega_scale=s.sensitivity_omega_scales, **mca)
    write_csv(sens, out, "sensitivity", markdown=True)

    log.stage("engines")
    from ._engagement_engines import run_engines
    engines = run_engines(s, strategy, out)

    log.stage("reproduction")
    def table(summ):
        return reproduction_table(
            a_m=s.a_m, limits=s.limits, omega_rad_s=s.path.omega_rad_s, predicted=predicted,
            reading_label=PaperReading().label, bench_params=s.bench_params,
            strategy=strategy, comp=comp, press=press, cf=cf, pts=pts_df, abl=abl, summ=summ,
            fzs=fzs, sens=sens, bands=bands, readings=read, conv=conv, with_settings=True)

    # the Monte Carlo rows' stability: the same table from the first half of the trials
    rep = with_sensitivity(table(summ), table(_summary(mcdf.iloc[: max(1, len(mcdf) // 2)],
                                                       pred)))
    write_csv(rep, out, "reproduction", markdown=True)
    wall = time.perf_counter() - t0
    params = {sec: dict(v) for sec, v in cfg.items()}
    params["derived"] = {"omega_rad_s": s.path.omega_rad_s, "f_zs_n": fzs,
                         "c33_identified_m_per_N": c33_id,
                         "c_effective_m_per_N": press["compliance_m_per_n"],
                         "eq4_3_compliance_m_per_N": strategy.c33_m_per_n,
                         "calibrated_slope": s.calibrated_slope}
    write_provenance(out, Provenance.stamp("engagement", params,
                                           seeds={"seed": s.seed}, wall_time_s=wall))
    return {"reproduction": rep, "eight_points": pts_df, "ablation": abl,
            "monte_carlo": summ, "contact_force": cf, "readings": read,
            "convergence": conv, "engines": engines, "wall_time_s": wall}


def build_setup(cfg: Mapping[str, Any]) -> EngagementSettings:
    """The settings of a study file (:func:`pegvib_opt.schemas.engagement.settings`)."""
    return settings(cfg)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/engagement.py`` and ``pegvib-opt study-engagement``."""
    from ._entry import study_main

    return study_main(
        argv, name="study-engagement",
        description="Chapter-4 engagement study on the simulated bench.",
        default_config="studies/engagement.toml", default_out="results/engagement", run=run,
        summary=lambda res: res["reproduction"].to_string(index=False, max_colwidth=60))
