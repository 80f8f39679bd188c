"""Workflow of ``make study-engagement``: paper chapter 4 on the simulated bench.

Steps (each writes tidy CSV with units in column names, figures as PNG + PDF):

1. Vibration parameters of the experiment (4.5): A = B from Eq 3.3 with the
   11.18 mm uncertainty square, ω from Eq 3.11, predicted sweep time from
   :func:`pegvib_opt.sweep.paper_sweep_time` → ``setup.csv``.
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
7. Sensitivity of the full strategy to the unstated choices (γ_max behind h2, the
   safety factor s) and to ω below the Eq 3.11 value → ``sensitivity.csv``/``.md``.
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

from .. import _validate as _v
from .._figures import new_figure, save_figure
from .._tables import write_csv
from ..engagement import experiments as ex
from ..engagement import plots
from ..engagement.bench import BenchParams, SimulatedBench, Surface, calibrate_slope
from ..engagement.experiments import PAPER, eight_points, monte_carlo, summarise, wilson_interval
from ..engagement.reproduction import reproduction_table
from ..engagement.strategy import StrategyParams
from ..errors import ParameterError
from ..geometry import PegHole, Uncertainty
from ..path import LissajousPath
from ..provenance import Provenance, write_provenance
from ..schemas import load_study_config, study_defaults
from ..search.sweep import PaperReading
from ..search.vibration import amplitudes, frequency_limits
from ..units import MM as _MM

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


def _merge(cfg: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    return load_study_config("engagement", cfg)


# ---------------------------------------------------------------------------- setup
class Setup:
    """Everything the experiments share (built from the merged config)."""

    def __init__(self, cfg: dict[str, dict[str, Any]]) -> None:
        sw, bc, st = cfg["sweep"], cfg["bench"], cfg["strategy"]
        self.cfg = cfg
        self.peg_hole = PegHole()
        self.tolerance = self.peg_hole.tolerance_box()
        half = _v.positive("uncertainty_side_mm", sw["uncertainty_side_mm"]) / 2.0
        self.uncertainty = Uncertainty.symmetric_mm(half)
        amp = amplitudes(self.uncertainty, self.tolerance)
        self.a_m, self.b_m = amp.a_m, amp.b_m
        k = _v.positive("k", sw["k"])
        theta = math.radians(_v.finite("theta_deg", sw["theta_deg"]))
        self.limits = frequency_limits(
            a_m=self.a_m, b_m=self.b_m, k=k, delay_s=_v.positive("stop_delay_s",
                                                                 bc["stop_delay_s"]),
            insertion_speed_m_s=_v.positive("insertion_speed_mm_s",
                                            sw["insertion_speed_mm_s"]) * _MM,
            chamfer_angle_rad=self.peg_hole.chamfer_angle_rad, peg_hole=self.peg_hole)
        om = sw["omega_rad_s"]
        omega = self.limits.omega_rad_s if om == "eq3.11" else _v.positive("omega_rad_s", om)
        self.path = LissajousPath(self.a_m, self.b_m, omega, k, theta)
        self.t_max_s = _v.positive("t_max_s", sw["t_max_s"])
        tilt = bc["peg_tilt_deg"]
        if not isinstance(tilt, (list, tuple)) or len(tilt) != 2:
            raise ParameterError("peg_tilt_deg must be [about x, about y]")
        surface = Surface(slope_y=_v.in_range("surface_slope_y", bc["surface_slope_y"], -0.2, 0.2),
                          waviness_amplitude_m=_v.nonnegative(
                              "waviness_amplitude_mm", bc["waviness_amplitude_mm"]) * _MM)
        self.bench_params = BenchParams(
            peg_hole=self.peg_hole, surface=surface,
            friction_coefficient=bc["friction_coefficient"], stop_delay_s=bc["stop_delay_s"],
            sample_rate_hz=bc["sample_rate_hz"], force_noise_n=bc["force_noise_n"],
            moment_noise_nm=bc["moment_noise_nm"],
            peg_tilt_rad=tuple(math.radians(_v.finite("peg_tilt_deg", x)) for x in tilt),
            force_limit_n=bc["force_limit_n"],
            depth_limit_m=_v.positive("depth_limit_mm", bc["depth_limit_mm"]) * _MM,
        )
        self.calibrated_slope = None
        if bc["recalibrate_slope"]:
            self.calibrated_slope = calibrate_slope(
                self.bench_params, LissajousPath(self.a_m, self.b_m, 4.0, k, 0.0),
                target_ptv_n=_v.positive("target_ptv_n", bc["target_ptv_n"]),
                depth_m=cfg["contact_force"]["depth_mm"] * _MM,
                duration_s=cfg["contact_force"]["duration_s"])
            self.bench_params = self.bench_params.replace(
                surface=surface.with_slope(0.0, self.calibrated_slope))
        self.bench = SimulatedBench(self.bench_params)
        self.strategy = StrategyParams(
            h_t_m=_v.positive("h_t_mm", st["h_t_mm"]) * _MM,
            safety_factor=st["safety_factor"],
            angular_error_max_rad=math.radians(_v.positive("angular_error_max_deg",
                                                           st["angular_error_max_deg"])),
            zero_force_n=st["zero_force_n"], peg_radius_m=self.peg_hole.peg_radius_m,
        )
        self.seed = int(cfg["run"]["seed"])
        self.n_jobs = _v.positive_int("n_jobs", cfg["run"]["n_jobs"])
        self.progress = bool(cfg["run"]["progress"])

    def points_m(self) -> np.ndarray:
        """The 8 initial contact points (see :func:`~pegvib_opt.engagement.experiments.eight_points`)."""
        return eight_points(self.a_m, self.b_m)

    def mc_args(self) -> dict[str, Any]:
        """Monte Carlo arguments shared by every experiment of the study."""
        u = self.uncertainty
        return dict(half_x_m=u.ux2_m, half_y_m=u.uy2_m, t_max_s=self.t_max_s,
                    batch=self.cfg["monte_carlo"]["batch"], n_jobs=self.n_jobs,
                    progress=self.progress)


def build_setup(cfg: Mapping[str, Any]) -> Setup:
    return Setup(_merge(cfg))


def _strategy(s: Setup, cf: pd.DataFrame, c_eff: float,
              c33_id: float) -> tuple[StrategyParams, float]:
    """The strategy with F_z,s ("measured" or given) and the Eq 4.3 compliance
    ("effective" from the press test, "identified" mount c33, or given in m/N)."""
    st = s.cfg["strategy"]
    fzs_measured = ex.measured_f_zs(cf, s.a_m / _MM)
    if st["f_zs_n"] == "measured" and not math.isfinite(fzs_measured):
        raise ParameterError(f"[contact_force] amplitudes_mm must include the study amplitude "
                             f"{s.a_m / _MM:.3f} mm (within 0.05 mm) when [strategy] f_zs_n = "
                             f"'measured'; or give f_zs_n in N")
    fzs = fzs_measured if st["f_zs_n"] == "measured" else _v.positive("f_zs_n", st["f_zs_n"])
    c33 = {"effective": c_eff, "identified": c33_id}.get(st["c33"])
    c33 = c33 if c33 is not None else _v.positive("c33", st["c33"])
    return s.strategy.replace(f_zs_n=fzs, c33_m_per_n=c33), fzs


def _write_contact_force(cf: pd.DataFrame, recs: dict, out: Path) -> None:
    amps = list(dict.fromkeys(cf["amplitude_mm"]))
    oms = list(dict.fromkeys(cf["omega_rad_s"]))
    fig, axes = new_figure(len(amps), len(oms), size=(3.2 * len(oms), 2.6 * len(amps)),
                           squeeze=False, sharey=True)
    for (i, j), rec in recs.items():
        plots.plot_contact_force(rec.samples, ax=axes[i][j],
                                 title=f"A = B = {amps[i]:g} mm, ω = {oms[j]:g} rad/s")
    save_figure(fig, out, "contact_force")
    write_csv(cf, out, "contact_force", markdown=True)


def _write_points(s: Setup, pts_df: pd.DataFrame, pts_res: list, out: Path) -> None:
    write_csv(pts_df, out, "eight_points", markdown=True)
    hist = []
    for i, r in enumerate(pts_res, 1):
        fig, ax = new_figure(size=(6.0, 3.2))
        plots.plot_forces(r.samples, events=r.event_log, ax=ax,
                          title=f"Forces, initial position at point {i} ({r.outcome}, "
                                f"search {r.search_time_s:.2f} s)")
        save_figure(fig, out, f"point_{i}_forces")
        fig, ax = new_figure(size=(6.0, 3.2))
        plots.plot_moments(r.samples, events=r.event_log, ax=ax,
                           title=f"Moments, initial position at point {i}")
        save_figure(fig, out, f"point_{i}_moments")
        h = pd.DataFrame(r.samples, columns=["t_s", "fx_n", "fy_n", "fz_n", "mx_nm", "my_nm",
                                             "mz_nm"])
        h.insert(0, "point", i)
        hist.append(h)
    write_csv(pd.concat(hist), out, "point_histories")
    ev = [{"point": i, "t_s": t, "event": note} for i, r in enumerate(pts_res, 1)
          for t, note in r.events]
    write_csv(pd.DataFrame(ev), out, "point_events")
    fig, ax = new_figure(size=(4.6, 4.6))
    tt = np.linspace(0.0, 2 * math.pi * 10 / s.path.omega_rad_s, 4000)
    cx, cy = s.path.position(tt)
    plots.plot_points(s.points_m() / _MM, path_xy_mm=np.column_stack([cx, cy]) / _MM,
                      uncertainty_half_mm=s.uncertainty.ux2_m / _MM,
                      capture_radius_mm=s.bench_params.capture_radius_m / _MM, ax=ax)
    save_figure(fig, out, "points")


def run(config: Mapping[str, Any], out_dir: str | Path, *,
        progress: bool | None = None) -> dict[str, Any]:
    """Run the whole study; return the main tables and the wall time.
    ``progress`` (when given) overrides ``[run] progress``. (About 100 lines: the
    study's steps in order, each a library call followed by its tables/figures.)"""
    t0 = time.perf_counter()
    cfg = _merge(config)
    if progress is not None:
        cfg["run"]["progress"] = bool(progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s = Setup(cfg)
    predicted = ex.predicted_sweep_times(s.path, s.tolerance, s.uncertainty)
    pred = predicted["at_omega"]
    cc, cfc, mc, sc = cfg["compliance"], cfg["contact_force"], cfg["monte_carlo"], cfg["sensitivity"]

    comp = ex.compliance_identification(s.bench, n_records=cc["n_records"], n_few=cc["n_few"],
                                        n_few_seeds=cc["n_few_seeds"], seed=s.seed)
    write_csv(comp["table"], out, "compliance")
    write_csv(comp["few"], out, "compliance_few_data")
    c33_id = comp["estimate"].c33_m_per_n
    pt = cfg["press_test"]
    press = ex.effective_compliance(
        s.bench, offset_m=tuple(_v.finite("offset_mm", x) * _MM for x in pt["offset_mm"]),
        depths_m=[_v.positive("depths_mm", x) * _MM for x in pt["depths_mm"]], seed=s.seed)
    write_csv(press["table"], out, "press_test")
    cf, recs = ex.contact_force_experiment(
        s.bench, cfc["amplitudes_mm"], cfc["omegas_rad_s"], k=s.path.k,
        theta_rad=s.path.theta_rad, depth_mm=cfc["depth_mm"], duration_s=cfc["duration_s"],
        seed=s.seed)
    _write_contact_force(cf, recs, out)
    strategy, fzs = _strategy(s, cf, press["compliance_m_per_n"], c33_id)
    write_csv(ex.setup_table(s.a_m, s.b_m, s.limits, s.path, predicted, s.bench_params,
                             strategy), out, "setup", markdown=True)

    pts_df, pts_res = ex.run_points(s.bench, s.path, strategy, s.points_m(), seed=s.seed,
                                    t_max_s=s.t_max_s, predicted_s=pred, label="full")
    _write_points(s, pts_df, pts_res, out)
    bd = cfg["bands"]
    bands = ex.prediction_bands(
        s.bench_params, s.path, strategy, tuple(s.points_m()[4]), amplitude_m=8.0 * _MM,
        depth_m=cfc["depth_mm"] * _MM, duration_s=cfc["duration_s"], seed=s.seed,
        friction_coefficient=bd["friction_coefficient"],
        center_height_m=[_v.positive("center_height_mm", h) * _MM
                         for h in bd["center_height_mm"]],
        slope_scale=bd["slope_scale"])
    write_csv(bands, out, "prediction_bands", markdown=True)

    mca = {**s.mc_args(), "cache_dir": Path(out) / ".cache"}  # chunks survive a kill
    n_abl = _v.positive_int("n_ablation_trials", mc["n_ablation_trials"])
    alt = c33_id if cfg["strategy"]["c33"] == "effective" else None
    abl, abl_pts = ex.ablations(s.bench_params, s.path, strategy, s.points_m(), seed=s.seed,
                                n_trials=n_abl, predicted_s=pred, mount_c33_m_per_n=alt,
                                **mca)
    write_csv(abl, out, "ablation", markdown=True)
    write_csv(abl_pts, out, "ablation_points", markdown=True)
    fig, ax = new_figure(size=(5.0, 3.4))
    plots.plot_outcomes(abl, ax=ax).set_title(f"Outcomes of {n_abl} random trials per variant")
    save_figure(fig, out, "ablation")

    mcdf = monte_carlo(s.bench_params, s.path, strategy, n_trials=mc["n_trials"], seed=s.seed,
                       desc="monte carlo", **mca)
    write_csv(mcdf, out, "monte_carlo_trials")
    summ = summarise(mcdf, "full")
    summ["predicted_sweep_time_s"] = pred
    summ["fraction_search_below_predicted"] = float(
        (mcdf["success"] & (mcdf["search_time_s"] <= pred)).mean())
    write_csv(pd.DataFrame([summ]), out, "monte_carlo_summary", markdown=True)
    fig, ax = new_figure()
    plots.plot_search_times(mcdf.loc[mcdf["success"], "search_time_s"].to_numpy(),
                            predicted_s=pred, paper_s=PAPER["sweep_time_s"], ax=ax)
    save_figure(fig, out, "monte_carlo_search_time")
    fig, ax = new_figure(size=(4.6, 4.6))
    plots.plot_offsets(mcdf, ax=ax)
    save_figure(fig, out, "monte_carlo_offsets")

    sens = ex.sensitivity_grid(
        s.bench_params, s.path, strategy, n_trials=sc["n_trials"], seed=s.seed + 200,
        angular_error_max_deg=sc["angular_error_max_deg"], safety_factor=sc["safety_factor"],
        omega_scale=sc["omega_scale"], **mca)
    write_csv(sens, out, "sensitivity", markdown=True)

    rep = reproduction_table(
        a_m=s.a_m, limits=s.limits, omega_rad_s=s.path.omega_rad_s, predicted=predicted,
        reading_label=PaperReading().label, bench_params=s.bench_params, strategy=strategy,
        comp=comp, press=press, cf=cf, pts=pts_df, abl=abl, summ=summ, fzs=fzs, sens=sens,
        bands=bands)
    write_csv(rep, out, "reproduction", markdown=True)
    wall = time.perf_counter() - t0
    params = {sec: dict(v) for sec, v in cfg.items()}
    params["derived"] = {"omega_rad_s": s.path.omega_rad_s, "f_zs_n": fzs,
                         "c33_identified_m_per_n": c33_id,
                         "c_effective_m_per_n": press["compliance_m_per_n"],
                         "eq4_3_compliance_m_per_n": strategy.c33_m_per_n,
                         "calibrated_slope": s.calibrated_slope}
    write_provenance(out, Provenance.stamp("engagement", params,
                                           seeds={"seed": s.seed}, wall_time_s=wall))
    return {"reproduction": rep, "eight_points": pts_df, "ablation": abl,
            "monte_carlo": summ, "contact_force": cf, "wall_time_s": wall}


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/engagement.py`` and ``pegvib-opt study-engagement``."""
    from ._entry import study_main

    return study_main(
        argv, name="study-engagement",
        description="Chapter-4 engagement study on the simulated bench.",
        default_config="studies/engagement.toml", default_out="results/engagement", run=run,
        summary=lambda res: res["reproduction"].to_string(index=False, max_colwidth=60))
