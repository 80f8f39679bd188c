"""The chapter-4 experiments as library functions with explicit arguments.

Each returns plain records / DataFrames (tidy, units in column names); nothing is
written or plotted here (the workflow does that). The Monte Carlo runs chunks of
trials through joblib; a chunk (:func:`run_chunk`) is a pure function of its
explicit arguments (bench parameters, path, strategy, half-sides of U, the chunk's
seed sequences, t_max), so a keyed cache or another backend can wrap it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from .. import _validate as _v
from ..paths.trajectories import LissajousPath
from ..units import MM as _MM
from .bench import SimulatedBench
from .calibration import compliance_identification, effective_compliance
from .params import BenchParams
from .strategy import ForceStrategy, StrategyParams

__all__ = [
    "PAPER",
    "eight_points",
    "wilson_interval",
    "predicted_sweep_times",
    "setup_table",
    "run_chunk",
    "monte_carlo",
    "summarise",
    "contact_force_experiment",
    "measured_f_zs",
    "run_points",
    "SAMPLE_COLUMNS",
    "trial_histories",
    "trial_events",
    "ablation_variants",
    "ablations",
    "sensitivity_grid",
    "compliance_identification",
    "effective_compliance",
    "prediction_bands",
    "readings",
    "convergence",
]

#: The paper's chapter-4 numbers the study compares with (PAPER-GUIDE.md).
PAPER = {
    "amplitude_mm": 4.0, "omega_eq37": 4.0, "omega_eq39": 8.4, "sweep_time_s": 4.71,
    "n_per_0p1mm": 42.0, "h_t_max_mm": 0.67, "ptv_a4": 42.0, "ptv_a8": 65.0,
    "point5_fz": 115.0, "point5_time": 0.172, "point3_moves": 3, "point8_moves": 2,
}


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


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (scipy's ``binomtest``);
    (NaN, NaN) for n = 0."""
    from scipy.stats import binomtest

    if n <= 0:
        return (math.nan, math.nan)
    ci = binomtest(int(successes), int(n)).proportion_ci(confidence, method="wilson")
    return (float(ci.low), float(ci.high))


def predicted_sweep_times(path: LissajousPath, tolerance, uncertainty) -> dict[str, float]:
    """The sweep time the paper's reading predicts (chapter 3 engine) at the path's ω
    (``at_omega``) and at the paper's rounded 4 rad/s (``at_4``), s."""
    from ..search.sweep import paper_sweep_time

    return {"at_omega": paper_sweep_time(path, tolerance, uncertainty).time_s,
            "at_4": paper_sweep_time(path.with_omega(4.0), tolerance, uncertainty).time_s}


def setup_table(a_m: float, b_m: float, limits, path: LissajousPath,
                predicted: dict[str, float], bench_params: BenchParams,
                strategy: StrategyParams) -> pd.DataFrame:
    """The study's derived settings as a (quantity, value, unit) table (the table
    mixes units, so each row states its own; "1" = dimensionless)."""
    lim, bp = limits, bench_params
    rows = [
        ("amplitude_a_mm", a_m / _MM, "mm"), ("amplitude_b_mm", b_m / _MM, "mm"),
        ("omega_eq3_7_rad_s", lim.delay_rad_s, "rad/s"),
        ("omega_eq3_9_rad_s", lim.chamfer_rad_s, "rad/s"),
        ("omega_used_rad_s", path.omega_rad_s, "rad/s"), ("k", path.k, "1"),
        ("theta_deg", math.degrees(path.theta_rad), "deg"),
        ("predicted_sweep_time_s", predicted["at_omega"], "s"),
        ("predicted_sweep_time_at_4rad_s_s", predicted["at_4"], "s"),
        ("rim_stiffness_N_per_0p1mm", bp.rim_stiffness_n_m * 1e-4, "N/(0.1 mm)"),
        ("contact_stiffness_N_per_mm", bp.contact_stiffness_n_m * _MM, "N/mm"),
        ("surface_slope_y", bp.surface.slope_y, "1"),
        ("capture_radius_mm", bp.capture_radius_m / _MM, "mm"),
        ("h_t_mm", strategy.h_t_m / _MM, "mm"), ("h2_mm", strategy.h2_m / _MM, "mm"),
        ("h_t_limit_mm", bp.shutdown_force_n / bp.rim_stiffness_n_m / _MM, "mm"),
        ("force_limit_n", bp.force_limit_n, "N"),
        ("depth_limit_mm", bp.depth_limit_m / _MM, "mm"),
        ("eq4_3_compliance_m_per_N", strategy.c33_m_per_n, "m/N"),
    ]
    return pd.DataFrame(rows, columns=["quantity", "value", "unit"])


# --------------------------------------------------------------------- monte carlo
def run_chunk(bench_params: BenchParams, path, strategy: StrategyParams, half_x_m: float,
              half_y_m: float, seeds: Sequence[np.random.SeedSequence],
              t_max_s: float) -> list[dict]:
    """One chunk of Monte Carlo trials (pure): for each seed sequence, an offset
    uniform in [−half_x, half_x] × [−half_y, half_y] and a trial with that
    generator's sensor noise; returns the trials' summary records."""
    return trial_rows(SimulatedBench(bench_params), path, strategy, half_x_m, half_y_m, seeds,
                      t_max_s)


def trial_rows(bench, path, strategy: StrategyParams, half_x_m: float, half_y_m: float,
               seeds: Sequence[np.random.SeedSequence], t_max_s: float) -> list[dict]:
    """The trials of :func:`run_chunk` on any bench with ``run_trial`` (ours or MuJoCo's):
    per seed sequence the offset, then the sensor noise, from one generator."""
    rows = []
    for ss in seeds:
        rng = np.random.default_rng(ss)
        off = (rng.uniform(-half_x_m, half_x_m), rng.uniform(-half_y_m, half_y_m))
        r = bench.run_trial(ForceStrategy(strategy), path, off, rng=rng, t_max_s=t_max_s,
                            keep_trace=False)
        rows.append(r.summary())
    return rows


def monte_carlo(bench_params: BenchParams, path, strategy: StrategyParams, *,
                half_x_m: float, half_y_m: float, n_trials: int, seed: int,
                t_max_s: float = 60.0, batch: int = 25, n_jobs: int = 1,
                progress: bool = False, desc: str = "monte carlo",
                cache_dir=None) -> pd.DataFrame:
    """``n_trials`` trials with offsets uniform in U and sensor noise; per-trial
    generators spawned from ``seed`` (results do not depend on ``n_jobs``, ``batch`` or
    the backend). Chunks of ``batch`` trials run through
    :func:`pegvib_opt.parallel.run_chunks`: local processes or a Dask cluster, and with
    ``cache_dir`` each finished chunk is kept (keyed by its parameters and the code), so
    a killed study loses at most the chunks in flight."""
    from ..runs.parallel import run_chunks

    n = _v.positive_int("n_trials", n_trials)
    bsz = _v.positive_int("batch", batch)
    seeds = np.random.SeedSequence(seed).spawn(n)
    chunks = [seeds[i:i + bsz] for i in range(0, n, bsz)]
    args = [(bench_params, path, strategy, half_x_m, half_y_m, ch, t_max_s) for ch in chunks]
    parts = run_chunks(run_chunk, args, cache_dir=cache_dir,
                       n_jobs=_v.positive_int("n_jobs", n_jobs), progress=progress, desc=desc)
    rows = [row for part in parts for row in part]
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
    # Step-9 rejections beyond the stops the bench diagnoses as wrong: the peg was in
    # the mouth, but the h2 move-down met the chamfer and read force
    if "n_false_detections" in df:
        wrong = df["n_lost_contact_outside"] + df["n_overshoots"]
        out["true_stops_rejected_per_trial"] = float(
            (df["n_false_detections"] - wrong).clip(lower=0).mean())
    if "peak_search_fz_n" in df:
        out["peak_search_fz_n_max"] = float(df["peak_search_fz_n"].max())
    out["peak_force_n_mean"] = float(df["peak_force_n"].mean())
    out["peak_force_n_max"] = float(df["peak_force_n"].max())
    out["max_lateral_deflection_mm_mean"] = float(df["max_lateral_deflection_mm"].mean())
    out["max_lateral_deflection_mm_max"] = float(df["max_lateral_deflection_mm"].max())
    out["max_tilt_deg_max"] = float(df["max_tilt_deg"].max())
    if "shutdown_cause" in df:
        for cause in ("force_limit", "force_hold"):
            out[f"shutdown_{cause}"] = float((df["shutdown_cause"] == cause).mean())
    if "fz_after_lift_n" in df:
        v = df["fz_after_lift_n"].to_numpy(float)
        v = v[np.isfinite(v)]
        out["fz_after_lift_n_mean"] = float(v.mean()) if len(v) else math.nan
        out["fz_after_lift_n_max"] = float(v.max()) if len(v) else math.nan
    if "n_depth_limited" in df:
        out["depth_limited_per_trial"] = float(df["n_depth_limited"].mean())
    if "circle_rule_engaged" in df:
        com = df[df["outcome"].isin(["engaged", "false_insert"])]
        out["circle_rule_success_rate"] = float(
            (com["circle_rule_engaged"] == True).sum() / n) if n else math.nan  # noqa: E712
        out["circle_rule_agreement"] = float(
            ((com["circle_rule_engaged"] == True) == com["success"]).mean()  # noqa: E712
        ) if len(com) else math.nan
    return out


# ----------------------------------------------------------------- contact force
def contact_force_experiment(bench: SimulatedBench, amplitudes_mm: Sequence[float],
                             omegas_rad_s: Sequence[float], *, k: float, theta_rad: float,
                             depth_mm: float, duration_s: float, seed: int):
    """The open-loop contact-force experiment (Figs 4.13–4.18) over amplitude × ω.
    Returns (table, records) with ``records[(i, j)]`` the
    :class:`~.params.ContactForceRecord` of amplitude i and ω j."""
    amps = [_v.positive("amplitudes_mm", a) for a in amplitudes_mm]
    oms = [_v.positive("omegas_rad_s", w) for w in omegas_rad_s]
    rows, recs = [], {}
    for i, a in enumerate(amps):
        for j, w in enumerate(oms):
            rng = np.random.default_rng(np.random.SeedSequence([seed, 3, i, j]))
            path = LissajousPath(a * _MM, a * _MM, w, k, theta_rad)
            rec = bench.contact_force_sweep(path, depth_m=depth_mm * _MM,
                                            duration_s=duration_s, rng=rng)
            recs[(i, j)] = rec
            rows.append({"amplitude_mm": a, "omega_rad_s": w, "depth_mm": depth_mm,
                         "ptv_fz_n": rec.ptv_fz_n, "ptv_fz_true_n": rec.ptv_true_fz_n,
                         "ptv_fx_n": rec.ptv_fx_n, "ptv_fy_n": rec.ptv_fy_n,
                         "mean_fz_n": float(rec.samples[:, 3].mean()),
                         "lost_contact": rec.lost_contact})
    return pd.DataFrame(rows), recs


def measured_f_zs(cf: pd.DataFrame, amplitude_mm: float, tol_mm: float = 0.05) -> float:
    """F_z,s as the paper took it: the largest sensed peak-to-valley f_z at the
    study's own amplitude (rows within ``tol_mm``); NaN when no row matches."""
    at_a = cf[np.abs(cf["amplitude_mm"] - amplitude_mm) <= tol_mm]
    return float(at_a["ptv_fz_n"].max()) if len(at_a) else math.nan


# --------------------------------------------------------------- the eight points
def run_points(bench: SimulatedBench, path, strategy: StrategyParams, points_m: np.ndarray, *,
               seed: int, t_max_s: float, predicted_s: float, label: str,
               paper_sweep_time_s: float = PAPER["sweep_time_s"]):
    """One trial from each initial point (noise seeded by ``[seed, 4, i]``).
    Returns (table, results)."""
    rows, results = [], []
    for i, pt in enumerate(points_m, 1):
        rng = np.random.default_rng(np.random.SeedSequence([seed, 4, i]))
        r = bench.run_trial(ForceStrategy(strategy), path, tuple(pt), rng=rng, t_max_s=t_max_s)
        results.append(r)
        row = {"variant": label, "point": i, **r.summary(),
               "predicted_sweep_time_s": predicted_s,
               "paper_predicted_sweep_time_s": paper_sweep_time_s}
        row["below_predicted"] = bool(r.success and r.search_time_s <= predicted_s)
        row["below_paper_4p71"] = bool(r.success and r.search_time_s <= paper_sweep_time_s)
        rows.append(row)
    return pd.DataFrame(rows), results


#: Columns of a trial's sensor samples in CSV (forces in N, moments in N·m).
SAMPLE_COLUMNS = ("t_s", "fx_n", "fy_n", "fz_n", "mx_Nm", "my_Nm", "mz_Nm")


def trial_histories(results: Sequence) -> pd.DataFrame:
    """The sensor samples of trials (``results[i]`` is point i + 1), one row per
    sample: ``point`` and :data:`SAMPLE_COLUMNS`."""
    parts = []
    for i, r in enumerate(results, 1):
        h = pd.DataFrame(r.samples, columns=list(SAMPLE_COLUMNS))
        h.insert(0, "point", i)
        parts.append(h)
    return pd.concat(parts, ignore_index=True)


def trial_events(results: Sequence) -> pd.DataFrame:
    """The event logs of trials (``results[i]`` is point i + 1): point, t_s, event."""
    return pd.DataFrame([{"point": i, "t_s": t, "event": note}
                         for i, r in enumerate(results, 1) for t, note in r.events],
                        columns=["point", "t_s", "event"])


# --------------------------------------------------------------------- ablations
def ablation_variants(strategy: StrategyParams,
                      mount_c33_m_per_n: float | None = None) -> dict[str, StrategyParams]:
    """The full strategy and its three ablations (no move-up, no h2 check, neither);
    with ``mount_c33_m_per_n`` also the full strategy with the mount's c33 in Eq 4.3
    instead of the effective compliance (``full_mount_c33``)."""
    out = {
        "full": strategy,
        "no_move_up": strategy.replace(move_up=False),
        "no_h2_check": strategy.replace(verify_h2=False),
        "neither": strategy.replace(move_up=False, verify_h2=False),
    }
    if mount_c33_m_per_n is not None:
        out["full_mount_c33"] = strategy.replace(c33_m_per_n=mount_c33_m_per_n)
    return out


def ablations(bench_params: BenchParams, path, strategy: StrategyParams, points_m: np.ndarray,
              *, half_x_m: float, half_y_m: float, n_trials: int, seed: int, t_max_s: float,
              predicted_s: float, mount_c33_m_per_n: float | None = None, batch: int = 25,
              n_jobs: int = 1, progress: bool = False, cache_dir=None):
    """Each variant of :func:`ablation_variants` on the points (noise seed ``seed``)
    and a Monte Carlo of ``n_trials`` (seed ``seed + 100 + variant index``; the
    ``full_mount_c33`` variant uses the full strategy's seed, so the two Eq 4.3
    compliances are compared on the same trials). Returns (summary, per-point table)."""
    bench = SimulatedBench(bench_params)
    rows, pts = [], []
    for vi, (name, sp) in enumerate(ablation_variants(strategy, mount_c33_m_per_n).items()):
        vi = 0 if name == "full_mount_c33" else vi
        pdf, _ = run_points(bench, path, sp, points_m, seed=seed, t_max_s=t_max_s,
                            predicted_s=predicted_s, label=name)
        pts.append(pdf)
        df = monte_carlo(bench_params, path, sp, half_x_m=half_x_m, half_y_m=half_y_m,
                         n_trials=n_trials, seed=seed + 100 + vi, t_max_s=t_max_s, batch=batch,
                         n_jobs=n_jobs, progress=progress, desc=f"ablation {name}",
                         cache_dir=cache_dir)
        row = summarise(df, name)
        row["points_engaged"] = int(pdf["success"].sum())
        row["points_false_insert"] = int((pdf["outcome"] == "false_insert").sum())
        row["points_peak_force_n_max"] = float(pdf["peak_force_n"].max())
        row["points_fz_after_lift_n_max"] = float(pdf["fz_after_lift_n"].max())
        row["c33_eq4_3_m_per_N"] = sp.c33_m_per_n
        rows.append(row)
    return pd.DataFrame(rows), pd.concat(pts)


# ------------------------------------------------------------------- sensitivity
def sensitivity_grid(bench_params: BenchParams, path: LissajousPath, strategy: StrategyParams,
                     *, half_x_m: float, half_y_m: float, n_trials: int, seed: int,
                     t_max_s: float, angular_error_max_deg: Sequence[float],
                     safety_factor: Sequence[float], omega_scale: Sequence[float],
                     batch: int = 25, n_jobs: int = 1, progress: bool = False,
                     cache_dir=None) -> pd.DataFrame:
    """Monte Carlo of the strategy over γ_max × s, and over ω scaled below the path's
    value (the same seed for every setting: common random numbers)."""
    n = _v.positive_int("sensitivity n_trials", n_trials)
    mc = dict(half_x_m=half_x_m, half_y_m=half_y_m, n_trials=n, seed=seed, t_max_s=t_max_s,
              batch=batch, n_jobs=n_jobs, progress=progress, cache_dir=cache_dir)
    rows = []
    for g in angular_error_max_deg:
        for sf in safety_factor:
            sp = strategy.replace(angular_error_max_rad=math.radians(
                _v.positive("angular_error_max_deg", g)), safety_factor=sf)
            df = monte_carlo(bench_params, path, sp, desc=f"sensitivity gamma={g} s={sf}", **mc)
            rows.append({"angular_error_max_deg": g, "h2_mm": sp.h2_m / _MM,
                         "safety_factor": sf, "omega_rad_s": path.omega_rad_s,
                         **summarise(df, "full")})
    for f in omega_scale:
        f = _v.in_range("omega_scale", f, 0.0, 1.0, lo_open=True)
        sub = path.with_omega(path.omega_rad_s * f)
        df = monte_carlo(bench_params, sub, strategy, desc=f"sensitivity omega x{f}", **mc)
        rows.append({"angular_error_max_deg": math.degrees(strategy.angular_error_max_rad),
                     "h2_mm": strategy.h2_m / _MM, "safety_factor": strategy.safety_factor,
                     "omega_rad_s": sub.omega_rad_s, **summarise(df, "full")})
    return pd.DataFrame(rows).drop(columns=["variant"])


# ------------------------------------------------------------ prediction bands
def prediction_bands(bench_params: BenchParams, path: LissajousPath, strategy: StrategyParams,
                     point_m: tuple[float, float], *, amplitude_m: float,
                     depth_m: float, duration_s: float, seed: int,
                     friction_coefficient: Sequence[float], center_height_m: Sequence[float],
                     slope_scale: Sequence[float]) -> pd.DataFrame:
    """Sensitivity of the bench's predictions to the uncertain inputs, one at a time:
    the noise-free peak-to-valley f_z at amplitude ``amplitude_m`` (ω = 4 rad/s, the
    paper's A = 8 mm experiment) and the first-contact f_z at ``point_m`` (the
    paper's point 5), for each μ, compliance-centre height (the mount rebuilt with
    :func:`~.mount.mount_compliance`, contact spring unchanged) and surface-slope
    scale. Row ``nominal`` first (empty ``value`` and ``unit``: no parameter changed);
    ``unit`` is the unit of ``value`` ("1" = dimensionless)."""
    from .mount import mount_compliance

    cases = [("nominal", math.nan, "", bench_params)]
    cases += [("friction_coefficient", m, "1", bench_params.replace(friction_coefficient=m))
              for m in friction_coefficient]
    cases += [("center_height_mm", h / _MM, "mm", bench_params.replace(
        compliance=mount_compliance(center_height_m=h))) for h in center_height_m]
    surf = bench_params.surface
    cases += [("slope_scale", f, "1", bench_params.replace(surface=surf.with_slope(
        f * surf.slope_x, f * surf.slope_y))) for f in slope_scale]
    sweep = LissajousPath(amplitude_m, amplitude_m, 4.0, path.k, path.theta_rad)
    rows = []
    for name, value, unit, bp in cases:
        quiet = SimulatedBench(bp.replace(force_noise_n=0.0, moment_noise_nm=0.0))
        rec = quiet.contact_force_sweep(sweep, depth_m=depth_m, duration_s=duration_s)
        rng = np.random.default_rng(np.random.SeedSequence([seed, 6]))
        r = SimulatedBench(bp).run_trial(ForceStrategy(strategy), path, point_m, rng=rng,
                                         t_max_s=10.0)
        rows.append({"parameter": name, "value": value, "unit": unit,
                     "ptv_fz_true_n": rec.ptv_true_fz_n,
                     "point_first_contact_fz_n": r.first_contact_fz_n,
                     "rim_stiffness_N_per_0p1mm": bp.rim_stiffness_n_m * 1e-4})
    return pd.DataFrame(rows)


# ----------------------------------------------------------------- readings, step
def _headline(df: pd.DataFrame) -> dict[str, Any]:
    """Success (Wilson 95 %), median and P95 search time of the successes, and the
    largest true vertical force during the search."""
    n, ok = len(df), df[df["success"]]
    lo, hi = wilson_interval(len(ok), n)
    st = ok["search_time_s"].to_numpy(float)
    return {"n_trials": n, "success_rate": len(ok) / n, "success_ci95_lo": lo,
            "success_ci95_hi": hi,
            "search_time_s_median": float(np.median(st)) if len(st) else math.nan,
            "search_time_s_p95": float(np.percentile(st, 95)) if len(st) else math.nan,
            "peak_search_fz_n_max": float(df["peak_search_fz_n"].max()),
            "peak_force_n_max": float(df["peak_force_n"].max()),
            "shutdown": float((df["outcome"] == "shutdown").mean()),
            "false_insert": float((df["outcome"] == "false_insert").mean()),
            "timeout": float((df["outcome"] == "timeout").mean())}


def readings(bench_params: BenchParams, path, strategy: StrategyParams, points_m: np.ndarray,
             *, step9_returns: Sequence[str], zero_force_n: Sequence[float], n_trials: int,
             seed: int, half_x_m: float, half_y_m: float, t_max_s: float,
             predicted_s: float, batch: int = 25, n_jobs: int = 1, progress: bool = False,
             cache_dir=None, force_limit_paper_n: float = 280.0) -> pd.DataFrame:
    """Every reading of Fig 4.4 (``step9_return`` × "force equal to zero" threshold)
    on the same seeds: the 8 start points and ``n_trials`` random starts each. A
    reading *agrees with the paper* when all 8 points engage below the predicted
    sweep time and the vertical force stays below 280 N during the search (ch. 5:
    "engagement always succeeds within the calculated sweep time and ... the vertical
    force does not exceed the maximum allowed during the search phase")."""
    bench = SimulatedBench(bench_params)
    rows = []
    for ret in step9_returns:
        for zf in zero_force_n:
            sp = strategy.replace(step9_return=ret, zero_force_n=_v.positive("zero_force_n", zf))
            pts, _ = run_points(bench, path, sp, points_m, seed=seed, t_max_s=t_max_s,
                                predicted_s=predicted_s, label=ret)
            df = monte_carlo(bench_params, path, sp, half_x_m=half_x_m, half_y_m=half_y_m,
                             n_trials=n_trials, seed=seed, t_max_s=t_max_s, batch=batch,
                             n_jobs=n_jobs, progress=progress, cache_dir=cache_dir,
                             desc=f"reading {ret}, zero {zf:g} N")
            h = _headline(df)
            pk = max(h["peak_search_fz_n_max"], float(pts["peak_search_fz_n"].max()))
            n_ok = int(pts["success"].sum())
            n_fast = int(pts["below_predicted"].sum())
            rows.append({"step9_return": ret, "zero_force_n": float(zf),
                         "default": ret == strategy.step9_return
                         and float(zf) == strategy.zero_force_n,
                         "points_engaged": n_ok, "points_below_predicted": n_fast, **h,
                         "points_peak_search_fz_n": float(pts["peak_search_fz_n"].max()),
                         "agrees_with_paper": bool(n_fast == len(points_m)
                                                   and pk <= force_limit_paper_n)})
    return pd.DataFrame(rows)


def convergence(bench_params: BenchParams, path, strategy: StrategyParams, *,
                step_fractions: Sequence[float], n_trials: int, seed: int, half_x_m: float,
                half_y_m: float, t_max_s: float, batch: int = 25, n_jobs: int = 1,
                progress: bool = False, cache_dir=None) -> pd.DataFrame:
    """The headline Monte Carlo at ``bench_params.dt_max_s`` × each fraction, on the
    same seeds; ``d_success_pp`` the change of success (percentage points) from the
    finest step; per trial against the finest step (same seed): ``flipped_engaged``
    trials engaged at one step and not at the other, ``flipped_shutdown`` the same for
    a shutdown, ``flipped_outcome`` any other outcome."""
    rows, outcomes = [], []
    for f in step_fractions:
        f = _v.in_range("step_fractions", f, 0.0, 1.0, lo_open=True)
        bp = bench_params.replace(dt_max_s=bench_params.dt_max_s * f)
        df = monte_carlo(bp, path, strategy, half_x_m=half_x_m, half_y_m=half_y_m,
                         n_trials=n_trials, seed=seed, t_max_s=t_max_s, batch=batch,
                         n_jobs=n_jobs, progress=progress, cache_dir=cache_dir,
                         desc=f"step x{f:g}")
        outcomes.append(df["outcome"].to_numpy())
        rows.append({"contact_model": bp.contact_model, "step_fraction": f,
                     "max_step_ms": bp.dt_max_s * 1e3, **_headline(df),
                     "unconverged_steps_per_trial": float(df["n_unconverged_steps"].mean())})
    out = pd.DataFrame(rows)
    i_fine = int(out["max_step_ms"].idxmin())
    out["d_success_pp"] = 100.0 * (out["success_rate"] - out.loc[i_fine, "success_rate"])
    ref = outcomes[i_fine]
    out["flipped_engaged"] = [int(((o == "engaged") != (ref == "engaged")).sum())
                              for o in outcomes]
    out["flipped_shutdown"] = [int(((o == "shutdown") != (ref == "shutdown")).sum())
                               for o in outcomes]
    out["flipped_outcome"] = [int((o != ref).sum()) for o in outcomes]
    return out
