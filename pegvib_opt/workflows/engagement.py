"""Workflow of ``make study-engagement``: paper chapter 4 on the simulated bench.

Steps (each writes tidy CSV with units in column names, figures as PNG + PDF):

1. Vibration parameters of the experiment (4.5): A = B from Eq 3.3 with the
   11.18 mm uncertainty square, ω from Eq 3.11, predicted sweep time from
   :func:`pegvib_opt.sweep.paper_sweep_time` → ``setup.csv``.
2. Compliance identification (cvxpy) from a noisy bench record; the identified c33
   goes into Eq 4.3; few-data comparison PSD vs symmetric-only →
   ``compliance.csv``, ``compliance_few_data.csv``.
3. Contact force against amplitude and ω at 0.2 mm depth (Figs 4.13–4.18) →
   ``contact_force.csv``, ``contact_force.png``; the measured peak-to-valley at the
   study amplitude becomes F_z,s (as in the paper).
4. The 8 initial contact points (Fig 4.6 analogue) with the full strategy →
   ``eight_points.csv``/``.md``, ``points.png``, ``point_<i>_forces.png`` and
   ``point_<i>_moments.png`` (Figs 4.7–4.12, A.1–A.10), ``point_histories.csv``.
5. Ablations (no move-up, no h2 check, neither) on the 8 points and a Monte Carlo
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

import copy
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
from ..engagement.bench import BenchParams, SimulatedBench, Surface, calibrate_slope
from ..engagement.compliance import identify_compliance, scaled_error
from ..engagement.plots import (
    plot_contact_force,
    plot_forces,
    plot_moments,
    plot_outcomes,
    plot_points,
    plot_search_times,
)
from ..engagement.strategy import ForceStrategy, StrategyParams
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

PAPER = {
    "amplitude_mm": 4.0, "omega_eq37": 4.0, "omega_eq39": 8.4, "sweep_time_s": 4.71,
    "n_per_0p1mm": 42.0, "h_t_max_mm": 0.67, "ptv_a4": 42.0, "ptv_a8": 65.0,
    "point5_fz": 115.0, "point5_time": 0.172, "point3_moves": 3, "point8_moves": 2,
}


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
        """The 8 initial contact points (see :func:`eight_points`)."""
        return eight_points(self.a_m, self.b_m)


def build_setup(cfg: Mapping[str, Any]) -> Setup:
    return Setup(_merge(cfg))


def eight_points(a_m: float, b_m: float) -> np.ndarray:
    """The 8 initial contact points (Fig 4.6 is lost): corners and edge midpoints of
    the square of half-sides A, B around the sweep centre, numbered anticlockwise
    from (−A, −B): 1 (−A,−B), 2 (0,−B), 3 (A,−B), 4 (A,0), 5 (A,B), 6 (0,B),
    7 (−A,B), 8 (−A,0). Point 5 is the one the table initially moves toward (for
    θ = 0 the table starts along (+A, +kB)), as the paper says of its point 5; its
    0.172 s search time is only possible for a point about (A, B) (the hole is within
    w + cR of it after ≈ 0.15 s), not for the U corner (5.59, 5.59) mm, which the path
    never brings within w + cR = 2.25 mm (closest approach 2.26 mm in 60 s)."""
    a, b = a_m, b_m
    return np.array([(-a, -b), (0, -b), (a, -b), (a, 0), (a, b), (0, b), (-a, b), (-a, 0)],
                    float)


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95 % for z = 1.96)."""
    if n <= 0:
        return (math.nan, math.nan)
    p = successes / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, c - h), min(1.0, c + h))


# --------------------------------------------------------------------- monte carlo
def _batch(bench_params, path, strategy, half_x, half_y, seeds, t_max):
    bench = SimulatedBench(bench_params)
    rows = []
    for ss in seeds:
        rng = np.random.default_rng(ss)
        off = (rng.uniform(-half_x, half_x), rng.uniform(-half_y, half_y))
        r = bench.run_trial(ForceStrategy(strategy), path, off, rng=rng, t_max_s=t_max,
                            keep_trace=False)
        rows.append(r.summary())
    return rows


def monte_carlo(setup: Setup, strategy: StrategyParams, n_trials: int, *, seed: int,
                batch: int = 25, desc: str = "monte carlo") -> pd.DataFrame:
    """``n_trials`` trials with offsets uniform in U and sensor noise; per-trial
    generators spawned from ``seed`` (results do not depend on n_jobs)."""
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    n = _v.positive_int("n_trials", n_trials)
    bsz = _v.positive_int("batch", batch)
    seeds = np.random.SeedSequence(seed).spawn(n)
    chunks = [seeds[i:i + bsz] for i in range(0, n, bsz)]
    u = setup.uncertainty
    jobs = (delayed(_batch)(setup.bench_params, setup.path, strategy, u.ux2_m, u.uy2_m, ch,
                            setup.t_max_s) for ch in chunks)
    out = Parallel(n_jobs=setup.n_jobs, return_as="generator")(jobs)
    rows = []
    for part in tqdm(out, total=len(chunks), desc=desc, disable=not setup.progress):
        rows.extend(part)
    df = pd.DataFrame(rows)
    df.insert(0, "trial", np.arange(n))
    return df


def summarise(df: pd.DataFrame, label: str) -> dict[str, Any]:
    """Success rate with a Wilson 95 % interval; search and engagement times (mean,
    P95) over successes; failure counts; force and deflection peaks."""
    n = len(df)
    ok = df[df["success"]]
    lo, hi = wilson_interval(len(ok), n)
    out = {"variant": label, "n_trials": n, "success_rate": len(ok) / n if n else math.nan,
           "success_ci95_lo": lo, "success_ci95_hi": hi}
    for o in ("engaged", "false_insert", "shutdown", "timeout"):
        out[o] = float((df["outcome"] == o).mean()) if n else math.nan
    for col in ("search_time_s", "engagement_time_s"):
        v = ok[col].to_numpy(float)
        out[f"{col}_mean"] = float(v.mean()) if len(v) else math.nan
        out[f"{col}_p95"] = float(np.percentile(v, 95)) if len(v) else math.nan
    out["search_movements_mean"] = float(df["n_search_movements"].mean())
    out["lost_contact_outside_per_trial"] = float(df["n_lost_contact_outside"].mean())
    out["overshoots_per_trial"] = float(df["n_overshoots"].mean())
    out["peak_force_n_mean"] = float(df["peak_force_n"].mean())
    out["peak_force_n_max"] = float(df["peak_force_n"].max())
    out["max_lateral_deflection_mm_mean"] = float(df["max_lateral_deflection_mm"].mean())
    out["max_lateral_deflection_mm_max"] = float(df["max_lateral_deflection_mm"].max())
    out["max_tilt_deg_max"] = float(df["max_tilt_deg"].max())
    return out


# ------------------------------------------------------------------------ the study
def _setup_table(s: Setup, predicted: dict[str, float]) -> pd.DataFrame:
    lim = s.limits
    rows = [
        ("amplitude_a_mm", s.a_m / _MM), ("amplitude_b_mm", s.b_m / _MM),
        ("omega_eq3_7_rad_s", lim.delay_rad_s), ("omega_eq3_9_rad_s", lim.chamfer_rad_s),
        ("omega_used_rad_s", s.path.omega_rad_s), ("k", s.path.k),
        ("theta_deg", math.degrees(s.path.theta_rad)),
        ("predicted_sweep_time_s", predicted["at_omega"]),
        ("predicted_sweep_time_at_4rad_s_s", predicted["at_4"]),
        ("rim_stiffness_n_per_0p1mm", s.bench_params.rim_stiffness_n_m * 1e-4),
        ("contact_stiffness_n_per_mm", s.bench_params.contact_stiffness_n_m * _MM),
        ("surface_slope_y", s.bench_params.surface.slope_y),
        ("capture_radius_mm", s.bench_params.capture_radius_m / _MM),
        ("h_t_mm", s.strategy.h_t_m / _MM), ("h2_mm", s.strategy.h2_m / _MM),
        ("h_t_limit_mm", s.bench_params.shutdown_force_n / s.bench_params.rim_stiffness_n_m
         / _MM),
    ]
    return pd.DataFrame(rows, columns=["quantity", "value"])


def _predicted(s: Setup) -> dict[str, float]:
    try:
        from ..search.sweep import paper_sweep_time
    except ImportError:  # pragma: no cover - sweep engine missing
        return {"at_omega": math.nan, "at_4": math.nan}
    return {
        "at_omega": paper_sweep_time(s.path, s.tolerance, s.uncertainty).time_s,
        "at_4": paper_sweep_time(s.path.with_omega(4.0), s.tolerance, s.uncertainty).time_s,
    }


def _compliance(s: Setup, out: Path) -> dict[str, Any]:
    cc = s.cfg["compliance"]
    truth = np.asarray(s.bench_params.compliance)
    rng = np.random.default_rng(np.random.SeedSequence([s.seed, 1]))
    w, d = s.bench.compliance_record(_v.positive_int("n_records", cc["n_records"]), rng)
    est = identify_compliance(w, d, psd=True)
    names = ["fx", "fy", "fz", "mx", "my", "mz"]
    rows = [{"row": names[i], "col": names[j], "true": truth[i, j],
             "identified": est.compliance[i, j]} for i in range(6) for j in range(i, 6)]
    write_csv(pd.DataFrame(rows), out, "compliance")
    few = []
    n_few = _v.positive_int("n_few", cc["n_few"])
    for seed in range(_v.positive_int("n_few_seeds", cc["n_few_seeds"])):
        r = np.random.default_rng(np.random.SeedSequence([s.seed, 2, seed]))
        wf, df_ = s.bench.compliance_record(n_few, r)
        a = identify_compliance(wf, df_, psd=True)
        b = identify_compliance(wf, df_, psd=False)
        few.append({"seed": seed, "n_records": n_few,
                    "error_psd": scaled_error(a.compliance, truth),
                    "error_symmetric_only": scaled_error(b.compliance, truth),
                    "min_eig_symmetric_only": b.min_eigenvalue})
    few_df = pd.DataFrame(few)
    write_csv(few_df, out, "compliance_few_data")
    return {"estimate": est, "error": scaled_error(est.compliance, truth),
            "c33_true": float(truth[2, 2]), "few": few_df}


def _contact_force(s: Setup, out: Path) -> pd.DataFrame:
    cf = s.cfg["contact_force"]
    amps = [_v.positive("amplitudes_mm", a) for a in cf["amplitudes_mm"]]
    oms = [_v.positive("omegas_rad_s", w) for w in cf["omegas_rad_s"]]
    rows = []
    fig, axes = new_figure(len(amps), len(oms), size=(3.2 * len(oms), 2.6 * len(amps)),
                           squeeze=False, sharey=True)
    for i, a in enumerate(amps):
        for j, w in enumerate(oms):
            rng = np.random.default_rng(np.random.SeedSequence([s.seed, 3, i, j]))
            path = LissajousPath(a * _MM, a * _MM, w, s.path.k, s.path.theta_rad)
            rec = s.bench.contact_force_sweep(path, depth_m=cf["depth_mm"] * _MM,
                                              duration_s=cf["duration_s"], rng=rng)
            rows.append({"amplitude_mm": a, "omega_rad_s": w, "depth_mm": cf["depth_mm"],
                         "ptv_fz_n": rec.ptv_fz_n, "ptv_fz_true_n": rec.ptv_true_fz_n,
                         "ptv_fx_n": rec.ptv_fx_n, "ptv_fy_n": rec.ptv_fy_n,
                         "mean_fz_n": float(rec.samples[:, 3].mean()),
                         "lost_contact": rec.lost_contact})
            plot_contact_force(rec.samples, ax=axes[i][j],
                               title=f"A = B = {a:g} mm, ω = {w:g} rad/s")
    save_figure(fig, out, "contact_force")
    df = pd.DataFrame(rows)
    write_csv(df, out, "contact_force", markdown=True)
    return df


def _points(s: Setup, strategy: StrategyParams, predicted: float, out: Path | None,
            label: str) -> tuple[pd.DataFrame, list]:
    rows, results = [], []
    for i, pt in enumerate(s.points_m(), 1):
        rng = np.random.default_rng(np.random.SeedSequence([s.seed, 4, i]))
        r = s.bench.run_trial(ForceStrategy(strategy), s.path, tuple(pt), rng=rng,
                              t_max_s=s.t_max_s)
        results.append(r)
        row = {"variant": label, "point": i, **r.summary(),
               "predicted_sweep_time_s": predicted,
               "paper_predicted_sweep_time_s": PAPER["sweep_time_s"]}
        row["below_predicted"] = bool(r.success and r.search_time_s <= predicted)
        row["below_paper_4p71"] = bool(r.success and r.search_time_s <= PAPER["sweep_time_s"])
        rows.append(row)
        if out is not None:
            fig, ax = new_figure(size=(6.0, 3.2))
            plot_forces(r.samples, events=r.events, ax=ax,
                        title=f"Forces, initial position at point {i} ({r.outcome}, "
                              f"search {r.search_time_s:.2f} s)")
            save_figure(fig, out, f"point_{i}_forces")
            fig, ax = new_figure(size=(6.0, 3.2))
            plot_moments(r.samples, events=r.events, ax=ax,
                         title=f"Moments, initial position at point {i}")
            save_figure(fig, out, f"point_{i}_moments")
    return pd.DataFrame(rows), results


def _sensitivity(s: Setup, strategy: StrategyParams, pred: float) -> pd.DataFrame:
    """Monte Carlo of the full strategy over γ_max × s, and over ω scaled below Eq 3.11
    (the same seed for every setting: common random numbers)."""
    sc = s.cfg["sensitivity"]
    n = _v.positive_int("sensitivity n_trials", sc["n_trials"])
    batch = s.cfg["monte_carlo"]["batch"]
    rows = []
    for g in sc["angular_error_max_deg"]:
        for sf in sc["safety_factor"]:
            sp = strategy.replace(angular_error_max_rad=math.radians(
                _v.positive("angular_error_max_deg", g)), safety_factor=sf)
            df = monte_carlo(s, sp, n, seed=s.seed + 200, batch=batch,
                             desc=f"sensitivity gamma={g} s={sf}")
            rows.append({"angular_error_max_deg": g, "h2_mm": sp.h2_m / _MM,
                         "safety_factor": sf, "omega_rad_s": s.path.omega_rad_s,
                         **summarise(df, "full")})
    for f in sc["omega_scale"]:
        f = _v.in_range("omega_scale", f, 0.0, 1.0, lo_open=True)
        sub = copy.copy(s)
        sub.path = s.path.with_omega(s.path.omega_rad_s * f)
        df = monte_carlo(sub, strategy, n, seed=s.seed + 200, batch=batch,
                         desc=f"sensitivity omega x{f}")
        rows.append({"angular_error_max_deg": math.degrees(strategy.angular_error_max_rad),
                     "h2_mm": strategy.h2_m / _MM, "safety_factor": strategy.safety_factor,
                     "omega_rad_s": sub.path.omega_rad_s, **summarise(df, "full")})
    df = pd.DataFrame(rows).drop(columns=["variant"])
    return df


def _verdict(paper: float, ours: float, tol: float = 0.15) -> tuple[str, str]:
    """Verdict for a number measured on the paper's real bench against our simulated one:
    "reproduced" within ±tol of the paper's value (the rule is appended to the reason)."""
    rule = f"rule: reproduced if within ±{tol:.0%} of the paper's value"
    if not (math.isfinite(ours) and math.isfinite(paper)):
        return "differs", rule
    return ("reproduced" if abs(ours - paper) <= tol * abs(paper) else "differs"), rule


def run(config: Mapping[str, Any], out_dir: str | Path, *,
        progress: bool | None = None) -> dict[str, Any]:
    """Run the whole study; return the main tables and the wall time.
    ``progress`` (when given) overrides ``[run] progress``."""
    t0 = time.perf_counter()
    cfg = _merge(config)
    if progress is not None:
        cfg["run"]["progress"] = bool(progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s = Setup(cfg)
    predicted = _predicted(s)
    pred = predicted["at_omega"]

    comp = _compliance(s, out)
    c33_id = comp["estimate"].c33_m_per_n
    cf = _contact_force(s, out)
    a_mm = s.a_m / _MM
    # F_z,s as the paper took it: the largest sensed peak-to-valley at the study's own
    # amplitude (A = 3.999 mm here; the experiment's 4 mm row is the nearest)
    at_a = cf[np.abs(cf["amplitude_mm"] - a_mm) <= 0.05]
    st_cfg = cfg["strategy"]
    if st_cfg["f_zs_n"] == "measured" and not len(at_a):
        raise ParameterError(f"[contact_force] amplitudes_mm must include the study amplitude "
                             f"{a_mm:.3f} mm (within 0.05 mm) when [strategy] f_zs_n = "
                             f"'measured'; or give f_zs_n in N")
    fzs_measured = float(at_a["ptv_fz_n"].max()) if len(at_a) else math.nan
    fzs = fzs_measured if st_cfg["f_zs_n"] == "measured" else _v.positive("f_zs_n",
                                                                           st_cfg["f_zs_n"])
    c33 = c33_id if st_cfg["c33"] == "identified" else _v.positive("c33", st_cfg["c33"])
    strategy = s.strategy.replace(f_zs_n=fzs, c33_m_per_n=c33)
    write_csv(_setup_table(s, predicted), out, "setup", markdown=True)

    # ---- the eight points
    pts_df, pts_res = _points(s, strategy, pred, out, "full")
    write_csv(pts_df, out, "eight_points", markdown=True)
    hist = []
    for i, r in enumerate(pts_res, 1):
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
    plot_points(s.points_m() / _MM, path_xy_mm=np.column_stack([cx, cy]) / _MM,
                uncertainty_half_mm=s.uncertainty.ux2_m / _MM,
                capture_radius_mm=s.bench_params.capture_radius_m / _MM, ax=ax)
    save_figure(fig, out, "points")

    # ---- ablations
    mc = cfg["monte_carlo"]
    variants = {
        "full": strategy,
        "no_move_up": strategy.replace(move_up=False),
        "no_h2_check": strategy.replace(verify_h2=False),
        "neither": strategy.replace(move_up=False, verify_h2=False),
    }
    abl_rows, abl_pts = [], []
    n_abl = _v.positive_int("n_ablation_trials", mc["n_ablation_trials"])
    for vi, (name, sp) in enumerate(variants.items()):
        pdf, _ = _points(s, sp, pred, None, name)
        abl_pts.append(pdf)
        df = monte_carlo(s, sp, n_abl, seed=s.seed + 100 + vi, batch=mc["batch"],
                         desc=f"ablation {name}")
        row = summarise(df, name)
        row["points_engaged"] = int(pdf["success"].sum())
        row["points_false_insert"] = int((pdf["outcome"] == "false_insert").sum())
        row["points_peak_force_n_max"] = float(pdf["peak_force_n"].max())
        abl_rows.append(row)
    abl = pd.DataFrame(abl_rows)
    write_csv(abl, out, "ablation", markdown=True)
    write_csv(pd.concat(abl_pts), out, "ablation_points", markdown=True)
    fig, ax = new_figure(size=(5.0, 3.4))
    plot_outcomes(abl, ax=ax)
    ax.set_title(f"Outcomes of {n_abl} random trials per variant")
    save_figure(fig, out, "ablation")

    # ---- Monte Carlo of the full strategy
    n_mc = _v.positive_int("n_trials", mc["n_trials"])
    mcdf = monte_carlo(s, strategy, n_mc, seed=s.seed, batch=mc["batch"], desc="monte carlo")
    write_csv(mcdf, out, "monte_carlo_trials")
    summ = summarise(mcdf, "full")
    summ["predicted_sweep_time_s"] = pred
    summ["fraction_search_below_predicted"] = float(
        (mcdf["success"] & (mcdf["search_time_s"] <= pred)).mean())
    write_csv(pd.DataFrame([summ]), out, "monte_carlo_summary", markdown=True)
    fig, ax = new_figure()
    plot_search_times(mcdf.loc[mcdf["success"], "search_time_s"].to_numpy(), predicted_s=pred,
                      paper_s=PAPER["sweep_time_s"], ax=ax)
    save_figure(fig, out, "monte_carlo_search_time")
    fig, ax = new_figure(size=(4.6, 4.6))
    for o, c in (("engaged", "tab:green"), ("false_insert", "tab:orange"),
                 ("shutdown", "tab:red"), ("timeout", "k")):
        sel = mcdf[mcdf["outcome"] == o]
        ax.plot(sel["offset_x_mm"], sel["offset_y_mm"], ".", color=c, ms=3, label=o)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="upper right", fontsize=7)
    save_figure(fig, out, "monte_carlo_offsets")

    # ---- sensitivity of the full strategy
    sens = _sensitivity(s, strategy, pred)
    write_csv(sens, out, "sensitivity", markdown=True)

    # ---- reproduction table
    rep = _reproduction(s, predicted, comp, cf, pts_df, abl, summ, fzs, sens)
    write_csv(rep, out, "reproduction", markdown=True)
    wall = time.perf_counter() - t0
    params = {sec: dict(v) for sec, v in cfg.items()}
    params["derived"] = {"omega_rad_s": s.path.omega_rad_s, "f_zs_n": fzs,
                         "c33_identified_m_per_n": c33_id,
                         "calibrated_slope": s.calibrated_slope}
    write_provenance(out, Provenance.stamp("engagement", params,
                                           seeds={"seed": s.seed}, wall_time_s=wall))
    return {"reproduction": rep, "eight_points": pts_df, "ablation": abl,
            "monte_carlo": summ, "contact_force": cf, "wall_time_s": wall}


def _sens_note(sens: pd.DataFrame, col: str, fmt: str) -> str:
    """One clause per sensitivity row: 'gamma 0.5 deg, s 0.2, omega 3.98: <value>'."""
    parts = []
    for _, r in sens.iterrows():
        parts.append(f"gamma {r['angular_error_max_deg']:g} deg/s {r['safety_factor']:g}/"
                     f"omega {r['omega_rad_s']:.2f}: {format(r[col], fmt)}")
    return "; ".join(parts)


def _reproduction(s, predicted, comp, cf, pts, abl, summ, fzs, sens) -> pd.DataFrame:
    lim = s.limits
    rows = []

    def add(claim, paper, ours, verdict, reason):
        if isinstance(verdict, tuple):  # from _verdict: (verdict, rule)
            verdict, rule = verdict
            reason = f"{reason} [{rule}]"
        rows.append({"claim": claim, "paper": paper, "ours": ours, "verdict": verdict,
                     "reason": reason})

    add("amplitude A = B = (11.18 - 3.18)/2 mm", 4.0, round(s.a_m / _MM, 4),
        _verdict(4.0, s.a_m / _MM, 0.01), "Eq 3.3 with the 11.18 mm square and T2 = 3.18 mm")
    add("omega from Eq 3.7 (rad/s)", 4.0, round(lim.delay_rad_s, 3),
        _verdict(4.0, lim.delay_rad_s, 0.02), "paper rounds 3.98 to 4")
    add("omega from Eq 3.9 (rad/s)", 8.4, round(lim.chamfer_rad_s, 3),
        _verdict(8.4, lim.chamfer_rad_s, 0.02), "v_i tan(45 deg)/sqrt(A^2+(kB)^2)")
    add("omega used (rad/s)", 4.0, round(s.path.omega_rad_s, 3),
        _verdict(4.0, s.path.omega_rad_s, 0.02),
        f"Eq 3.11, binding limit: {lim.binding}; we use the unrounded value")
    add("predicted sweep time (s)", 4.71, round(predicted["at_omega"], 3),
        _verdict(4.71, predicted["at_omega"], 0.05),
        f"pegvib_opt.sweep.paper_sweep_time (default reading {PaperReading().label}) at the "
        f"omega used; "
        f"{predicted['at_4']:.3f} s at 4 rad/s; the sweep engine's reading of 3.5 gives "
        "more than the paper's number")
    add("0.1 mm deeper gives about 42 N", 42.0,
        round(s.bench_params.rim_stiffness_n_m * 1e-4, 2), "input",
        "bench calibration: contact spring chosen so a rim contact in series with the "
        "mount gives 42 N per 0.1 mm")
    add("h_t limit (280/42)*0.1 mm", 0.67,
        round(s.bench_params.shutdown_force_n / s.bench_params.rim_stiffness_n_m / _MM, 3),
        "reproduced", f"follows from the 42 N/0.1 mm input; we use h_t = "
        f"{s.strategy.h_t_m / _MM:g} mm")
    a4 = cf[np.isclose(cf["amplitude_mm"], 4.0)]
    a8 = cf[np.isclose(cf["amplitude_mm"], 8.0)]
    if len(a4):
        add("peak-to-valley fz at A = 4 mm, 0.2 mm deep (N)", 42.0,
            round(float(a4["ptv_fz_n"].max()), 1), "calibrated",
            f"surface slope chosen so the noise-free value at omega = 4 is 42 N; sensed "
            f"(1 N noise) range over omega {a4['ptv_fz_n'].min():.1f}-"
            f"{a4['ptv_fz_n'].max():.1f} N; F_z,s used = {fzs:.1f} N")
    if len(a8):
        v = float(a8["ptv_fz_n"].mean())
        add("peak-to-valley fz at A = 8 mm, 0.2 mm deep (N)", 65.0, round(v, 1),
            _verdict(65.0, v), "prediction of the bench (tilt calibrated at 4 mm only); "
            "mean over omega")
    spread = max((float(g["ptv_fz_true_n"].max() - g["ptv_fz_true_n"].min())
                  for _, g in cf.groupby("amplitude_mm")), default=math.nan)
    add("peak-to-valley fz independent of omega (4, 5, 6 rad/s): spread (N)", 0.0,
        round(spread, 2), "reproduced" if spread < 3.0 else "differs",
        "largest noise-free spread over omega at one amplitude; quasi-static bench, so "
        "speed enters only through the friction direction")
    p5 = pts[pts["point"] == 5].iloc[0]
    add("point 5 first-contact fz (N)", 115.0, round(float(p5["first_contact_fz_n"]), 1),
        _verdict(115.0, float(p5["first_contact_fz_n"])),
        f"depends on h_t (ours {s.strategy.h_t_m / _MM:g} mm, paper's not given) and the "
        "surface height at the point")
    add("point 5 search time (s)", 0.172, round(float(p5["search_time_s"]), 3),
        _verdict(0.172, float(p5["search_time_s"]), 0.25),
        "point 5 placed at (A, B), the direction the table first moves; 25 Hz samples "
        "quantise the time to 0.04 s")
    for pt, moves in ((3, 3), (8, 2)):
        row = pts[pts["point"] == pt].iloc[0]
        ours = int(row["n_search_movements"])
        add(f"point {pt} search movements", moves, ours,
            "reproduced" if ours == moves else "differs",
            "our point numbering is a reconstruction (Fig 4.6 lost), so the per-point "
            "count is not comparable one to one; total over 8 points: "
            f"{int(pts['n_search_movements'].sum())}")
    nb = int(pts["below_paper_4p71"].sum())
    add("each of the 8 points engaged below the predicted 4.71 s", 8, nb,
        "reproduced" if nb == 8 else "differs",
        f"{int(pts['success'].sum())}/8 engaged; {int(pts['below_predicted'].sum())}/8 below "
        f"our predicted {predicted['at_omega']:.2f} s; false detections (stop delay "
        "carries the peg out of the mouth) add search time")
    full = abl[abl["variant"] == "full"].iloc[0]
    noh2 = abl[abl["variant"] == "no_h2_check"].iloc[0]
    nomu = abl[abl["variant"] == "no_move_up"].iloc[0]
    add("strategy removes Problem 1 (false detection); success rate without / with h2 check",
        "solved", f"{noh2['success_rate']:.3f} / {full['success_rate']:.3f}",
        "reproduced" if full["success_rate"] > noh2["success_rate"] + 0.1 else "differs",
        f"no-h2 false insertions {noh2['false_insert']:.3f} of trials")
    add("strategy removes Problem 2 (force, deflection); peak force without / with move-up (N)",
        "solved", f"{nomu['peak_force_n_max']:.0f} / {full['peak_force_n_max']:.0f}",
        "reproduced" if nomu["peak_force_n_max"] > full["peak_force_n_max"] else "differs",
        f"shutdowns without move-up {nomu['shutdown']:.3f}, with {full['shutdown']:.3f}; "
        f"max lateral deflection {nomu['max_lateral_deflection_mm_max']:.2f} vs "
        f"{full['max_lateral_deflection_mm_max']:.2f} mm")
    add("engagement always succeeds within the calculated sweep time (ch. 5)", 1.0,
        round(summ["fraction_search_below_predicted"], 3),
        _verdict(1.0, summ["fraction_search_below_predicted"], 0.02),
        f"Monte Carlo n = {summ['n_trials']}: success {summ['success_rate']:.3f} "
        f"[{summ['success_ci95_lo']:.3f}, {summ['success_ci95_hi']:.3f}], search time mean "
        f"{summ['search_time_s_mean']:.2f} s, P95 {summ['search_time_s_p95']:.2f} s; failures "
        f"are timeouts near the edges of U where the table carries the peg out of the "
        f"mouth during t_d each time (overshoots per trial "
        f"{summ['overshoots_per_trial']:.2f}); success rate by setting: "
        + _sens_note(sens, "success_rate", ".3f"))
    add("vertical force stays below 280 N during the search (ch. 5)", 280.0,
        round(summ["peak_force_n_max"], 1),
        "reproduced" if summ["peak_force_n_max"] <= 280.0 else "differs",
        "largest true contact force over all Monte Carlo trials: brief peaks after the h2 "
        "move-down of a false detection (no shutdown: it needs ~5 s above 280 N); largest "
        "force by setting: " + _sens_note(sens, "peak_force_n_max", ".0f"))
    add("identified c33 fed to Eq 4.3 (m/N)", "c33", f"{comp['estimate'].c33_m_per_n:.4g}",
        "input", f"true {comp['c33_true']:.4g}; whole-matrix scaled error "
        f"{comp['error']:.3%}")
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/engagement.py`` and ``pegvib-opt study-engagement``."""
    from ._entry import study_main

    return study_main(
        argv, name="study-engagement",
        description="Chapter-4 engagement study on the simulated bench.",
        default_config="studies/engagement.toml", default_out="results/engagement", run=run,
        summary=lambda res: res["reproduction"].to_string(index=False, max_colwidth=60))
