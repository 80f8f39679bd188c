"""Workflow of ``make study-impact``: paper Section 2.5 end to end.

Two-parameter sweeps of the SCARA impact model (analogues of Figs 2.9–2.26, one tidy
CSV per pair of figures plus PNG + PDF per figure), the claims table
``claims.csv`` / ``claims.md`` (claim, verdict, evidence with numbers) for every
qualitative claim of Section 2.5 listed in PAPER-GUIDE.md, and ``provenance.json``.
All evaluations are batched through CasADi ``map``.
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
from ..errors import ParameterError
from ..impact.plots import plot_map
from ..impact.scara import PARAMETER_NAMES, ScaraParameters, scara_impact_model
from ..provenance import Provenance, write_provenance
from ..schemas import load_study_config, study_defaults
from ..units import DEG

__all__ = ["run", "main", "DEFAULT_CONFIG", "nominal_point", "FIGURES"]


#: Every key of the study file with its default (from the schema, pegvib_opt/schemas/).
DEFAULT_CONFIG: dict[str, Any] = study_defaults("impact")

# figure pair -> (x variable, y variable)
FIGURES = {
    "fig2_09_10": ("e", "alpha_deg"),
    "fig2_11_12": ("mu", "alpha_deg"),
    "fig2_13_14": ("speed_m_s", "alpha_deg"),
    "fig2_15_16": ("theta1_deg", "theta2_deg"),
    "fig2_17_18": ("d3_m", "theta2_deg"),
    "fig2_19_20": ("theta4_deg", "theta2_deg"),
    "fig2_21_22": ("length_scale_1", "mass_scale_1"),
    "fig2_23_24": ("length_scale_2", "mass_scale_2"),
    "fig2_25_26": ("r3_m", "m3_kg"),
}
_LABELS = {
    "e": "coefficient of restitution e", "alpha_deg": "chamfer angle α (deg)",
    "mu": "coefficient of friction μ (= μ')", "speed_m_s": "insertion speed ḋ3 (m/s)",
    "theta1_deg": "θ1 (deg)", "theta2_deg": "θ2 (deg)", "d3_m": "d3 (m)", "theta4_deg": "θ4 (deg)",
    "length_scale_1": "link-1 length a1 (m)", "mass_scale_1": "link-1 mass m11+m12+m13 (kg)",
    "length_scale_2": "link-2 length a2 (m)", "mass_scale_2": "link-2 mass m21+m22+m23 (kg)",
    "r3_m": "link-3 radius r3 (m)", "m3_kg": "link-3 mass m3 (kg)",
}


def _merge(cfg: Mapping[str, Any]) -> dict[str, Any]:
    return load_study_config("impact", cfg)


def nominal_point(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword arguments of :meth:`ImpactModel.evaluate_batch` for the nominal point."""
    n = cfg["nominal"]
    q = np.array([n["theta1_deg"] * DEG, n["theta2_deg"] * DEG, n["d3_m"], n["theta4_deg"] * DEG])
    qd = np.array([n["theta1_dot_rad_s"], n["theta2_dot_rad_s"], n["insertion_speed_m_s"], n["theta4_dot_rad_s"]])
    mu = _v.nonnegative("nominal.mu", n["mu"])
    return {"q": q, "qd": qd, "alpha_rad": n["alpha_deg"] * DEG, "phi_rad": n["phi_deg"] * DEG,
            "e": n["e"], "mu": mu, "mu_prime": mu if n["mu_prime"] is None else n["mu_prime"],
            "dx_m": n["dx_m"], "dy_m": n["dy_m"]}


def _apply(var: str, vals: np.ndarray, kw: dict, params: dict, base: ScaraParameters) -> None:
    """Write the values of one swept variable into batch arguments (in place)."""
    N = vals.size
    if var == "alpha_deg":
        kw["alpha_rad"] = vals * DEG
    elif var in ("e",):
        kw["e"] = vals
    elif var == "mu":
        kw["mu"], kw["mu_prime"] = vals, vals
    elif var in ("speed_m_s", "theta1_deg", "theta2_deg", "d3_m", "theta4_deg"):
        j = {"speed_m_s": 2, "theta1_deg": 0, "theta2_deg": 1, "d3_m": 2, "theta4_deg": 3}[var]
        key = "qd" if var == "speed_m_s" else "q"
        arr = np.tile(np.asarray(kw[key], float).reshape(-1, 4)[0], (N, 1)) if np.ndim(kw[key]) == 1 else kw[key].copy()
        arr[:, j] = vals * (DEG if var.endswith("_deg") else 1.0)
        kw[key] = arr
    elif var.startswith("mass_scale_"):
        i = var[-1]
        for part in ("1", "2", "3"):
            name = f"m{i}{part}_kg"
            params[name] = vals * getattr(base, name)
    elif var.startswith("length_scale_"):
        name = f"a{var[-1]}_m"
        params[name] = vals * getattr(base, name)
    elif var in ("m3_kg", "r3_m"):
        params[var] = vals
    else:  # pragma: no cover - FIGURES is fixed
        raise ParameterError(f"unknown sweep variable {var!r}")


def _range(cfg, var):
    key = {"length_scale_1": "length_scale", "length_scale_2": "length_scale",
           "mass_scale_1": "mass_scale", "mass_scale_2": "mass_scale"}.get(var, var)
    return cfg["ranges"][key]


def sweep(cfg: Mapping[str, Any], xvar: str, yvar: str, *, n: int | None = None) -> pd.DataFrame:
    """Evaluate the model on an n×n grid of (xvar, yvar) around the nominal point."""
    model = scara_impact_model()
    base = ScaraParameters().replace(**cfg["robot"])
    n = n or cfg["grid"]["n"]
    xs = np.linspace(*_range(cfg, xvar), n)
    ys = np.linspace(*_range(cfg, yvar), n)
    X, Y = np.meshgrid(xs, ys)
    kw = nominal_point(cfg)
    params = {k: np.full(X.size, v) for k, v in zip(PARAMETER_NAMES, base.vector(), strict=False)}
    _apply(xvar, X.ravel(), kw, params, base)
    _apply(yvar, Y.ravel(), kw, params, base)
    q, qd = kw.pop("q"), kw.pop("qd")
    out = model.evaluate_batch(q, qd, params=params, **kw)
    df = pd.DataFrame({xvar: X.ravel(), yvar: Y.ravel()})
    for v, scale in (("length_scale_1", "a1_m"), ("length_scale_2", "a2_m")):
        if v in df:
            df[scale] = df[v] * getattr(base, scale)
    for v, i in (("mass_scale_1", 1), ("mass_scale_2", 2)):
        if v in df:
            df[f"m{i}_total_kg"] = df[v] * sum(getattr(base, f"m{i}{k}_kg") for k in (1, 2, 3))
    df["Pn_Ns"] = out["Pn"]
    df["gamma_deg"] = out["gamma"] / DEG
    df["vn_post_m_s"] = out["vn_post"]
    df["vt_post_m_s"] = out["vt_post"]
    return df


def _axis_values(df, var, base):
    col = {"length_scale_1": "a1_m", "length_scale_2": "a2_m", "mass_scale_1": "m1_total_kg",
           "mass_scale_2": "m2_total_kg"}.get(var, var)
    return col


def _grid(df, xvar, yvar, col):
    xs, ys = np.unique(df[xvar]), np.unique(df[yvar])
    return xs, ys, df.sort_values([yvar, xvar])[col].to_numpy().reshape(ys.size, xs.size)


# ---------------------------------------------------------------------------- claims
def _frac_sign(Z: np.ndarray, axis: int, sign: int) -> float:
    d = np.diff(Z, axis=axis)
    scale = np.abs(Z).max()
    return float(np.mean(sign * d > 1e-12 * scale))


def _linear_dev(x, y) -> float:
    """Max |residual| of the least-squares line, relative to the range of y."""
    A = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    return float(np.abs(A @ coef - y).max() / max(np.ptp(y), 1e-300))


def _relvar(v) -> float:
    v = np.asarray(v, float)
    return float(np.ptp(v) / max(np.abs(v).mean(), 1e-300))


def _line(cfg, var, n=61, **over):
    """1-D sweep of one variable at the nominal point (optionally with overrides)."""
    c = {k: dict(v) for k, v in cfg.items()}
    c["nominal"].update(over)
    lo, hi = _range(c, var)
    model = scara_impact_model()
    base = ScaraParameters().replace(**c["robot"])
    xs = np.linspace(lo, hi, n)
    kw = nominal_point(c)
    params = {k: np.full(n, v) for k, v in zip(PARAMETER_NAMES, base.vector(), strict=False)}
    _apply(var, xs, kw, params, base)
    q, qd = kw.pop("q"), kw.pop("qd")
    out = model.evaluate_batch(q, qd, params=params, **kw)
    return xs, out["Pn"], out["gamma"] / DEG


def _random_fd(cfg, var, rng, n_rand) -> tuple[float, float]:
    """Fraction of random configurations (θ2, θ4, φ, α, e) where Pn and γ increase with
    ``var`` (central difference of 1% of its nominal value / range)."""
    model = scara_impact_model()
    base = ScaraParameters().replace(**cfg["robot"])
    N = n_rand
    th2 = rng.uniform(10, 170, N) * DEG * rng.choice([-1, 1], N)
    q = np.column_stack([np.zeros(N), th2, np.full(N, 0.2), rng.uniform(-math.pi, math.pi, N)])
    kw0 = {"alpha_rad": rng.uniform(10, 80, N) * DEG, "phi_rad": rng.uniform(0, 2 * math.pi, N),
           "e": rng.uniform(0.05, 0.95, N), "mu": np.full(N, cfg["nominal"]["mu"]),
           "mu_prime": np.full(N, cfg["nominal"]["mu"] if cfg["nominal"]["mu_prime"] is None else cfg["nominal"]["mu_prime"]),
           "dx_m": cfg["nominal"]["dx_m"], "dy_m": cfg["nominal"]["dy_m"]}
    qd = np.array([0.0, 0.0, cfg["nominal"]["insertion_speed_m_s"], 0.0])
    res = []
    for sgn in (-1, 1):
        kw = dict(kw0)
        kw["q"], kw["qd"] = q.copy(), qd.copy()
        params = {k: np.full(N, v) for k, v in zip(PARAMETER_NAMES, base.vector(), strict=False)}
        if var == "e":
            kw["e"] = kw0["e"] + sgn * 0.01
        elif var == "alpha_deg":
            kw["alpha_rad"] = kw0["alpha_rad"] + sgn * 0.5 * DEG
        elif var == "mu":
            kw["mu"] = kw0["mu"] + sgn * 0.01 + 0.01
            kw["mu_prime"] = kw0["mu_prime"] + sgn * 0.01 + 0.01
        else:
            _apply(var, np.full(N, 1.0 + 0.01 * sgn) if "scale" in var else
                   np.full(N, getattr(base, var) * (1 + 0.01 * sgn)), kw, params, base)
        qq, qqd = kw.pop("q"), kw.pop("qd")
        res.append(model.evaluate_batch(qq, qqd, params=params, on_invalid="mask", **kw))
    ok = (res[0]["status"] == 0) & (res[1]["status"] == 0)
    dP = res[1]["Pn"][ok] - res[0]["Pn"][ok]
    dg = res[1]["gamma"][ok] - res[0]["gamma"][ok]
    return float(np.mean(dP > 0)), float(np.mean(dg > 0))


def claims_table(cfg: Mapping[str, Any], grids: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """One row per Section 2.5 claim (PAPER-GUIDE.md): claim, verdict, evidence."""
    rng = np.random.default_rng(int(cfg["claims"]["seed"]))
    n_rand = _v.positive_int("claims.n_random", cfg["claims"]["n_random"])
    nom = cfg["nominal"]
    rows = []

    def add(claim, verdict, evidence):
        rows.append({"claim": claim, "verdict": verdict, "evidence": evidence})

    # 1 Pn linear in e
    xs, P, g = _line(cfg, "e")
    dev = _linear_dev(xs, P)
    add("Pn is linear in e", "holds" if dev < 1e-6 else "contradicted",
        f"e in [{xs[0]:g}, {xs[-1]:g}] at the nominal point: max deviation from a straight line "
        f"{dev:.1e} of the range; Pn(e=0) = {P[0]:.4g} N s, Pn(e=1) = {P[-1]:.4g} N s "
        f"(ratio {P[-1] / P[0]:.4f}: Pn ∝ (1 + e), affine, not proportional to e)")
    # 2 Pn linear in insertion speed
    xs, P, g = _line(cfg, "speed_m_s")
    dev = _linear_dev(xs, P)
    add("Pn is linear in the insertion speed", "holds" if dev < 1e-6 else "contradicted",
        f"ḋ3 in [{xs[0]:g}, {xs[-1]:g}] m/s: max deviation from a line {dev:.1e} of the range; "
        f"Pn/ḋ3 = {P[0] / xs[0]:.5g} … {P[-1] / xs[-1]:.5g} N s per m/s")
    # 3 γ independent of insertion speed
    spread = float(np.ptp(g))
    xs2, P2, g2 = _line(cfg, "speed_m_s", theta1_dot_rad_s=cfg["claims"]["theta1_dot_rad_s"])
    add("γ does not depend on the insertion speed", "holds" if spread < 1e-9 else "contradicted",
        f"with the other joints at rest γ spans {spread:.1e} deg over ḋ3 in [{xs[0]:g}, {xs[-1]:g}] m/s "
        f"(γ = {g[0]:.4f} deg). Holds only because the pre-impact velocity is purely ḋ3: with "
        f"θ̇1 = {cfg['claims']['theta1_dot_rad_s']:g} rad/s γ varies from {g2.min():.2f} to {g2.max():.2f} deg")
    # 4 θ1, d3, θ̇4 no effect
    G = grids["fig2_15_16"]
    _, _, Z = _grid(G, "theta1_deg", "theta2_deg", "Pn_Ns")
    _, _, Zg = _grid(G, "theta1_deg", "theta2_deg", "gamma_deg")
    v1 = max(float(np.max(np.ptp(Z, axis=1) / Z.mean(axis=1))), float(np.max(np.ptp(Zg, axis=1))))
    G = grids["fig2_17_18"]
    _, _, Z = _grid(G, "d3_m", "theta2_deg", "Pn_Ns")
    _, _, Zg = _grid(G, "d3_m", "theta2_deg", "gamma_deg")
    v3 = max(float(np.max(np.ptp(Z, axis=1) / Z.mean(axis=1))), float(np.max(np.ptp(Zg, axis=1))))
    w4 = np.linspace(-3, 3, 31)
    c0 = {k: dict(v) for k, v in cfg.items()}
    off = float(cfg["claims"]["offset_m"])
    model = scara_impact_model()
    kw = nominal_point(c0)
    qd4 = np.tile(kw["qd"], (w4.size, 1))
    qd4[:, 3] = w4
    base = ScaraParameters().replace(**cfg["robot"]).vector()
    o = model.evaluate_batch(kw["q"], qd4, alpha_rad=kw["alpha_rad"], phi_rad=kw["phi_rad"], e=kw["e"],
                             mu=kw["mu"], mu_prime=kw["mu_prime"], dx_m=kw["dx_m"], dy_m=kw["dy_m"],
                             params=dict(zip(PARAMETER_NAMES, base, strict=False)))
    v4 = max(_relvar(o["Pn"]), float(np.ptp(o["gamma"] / DEG)))
    o2 = model.evaluate_batch(kw["q"], qd4, alpha_rad=kw["alpha_rad"], phi_rad=kw["phi_rad"], e=kw["e"],
                              mu=kw["mu"], mu_prime=kw["mu_prime"], dx_m=off, dy_m=0.0,
                              params=dict(zip(PARAMETER_NAMES, base, strict=False)))
    exact = max(v1, v3, v4) < 1e-9
    add("θ1, d3 and θ̇4 affect neither Pn nor γ", "holds" if exact else "contradicted",
        f"largest relative change of Pn (or change of γ in deg) over θ1 in [-180, 180] deg: {v1:.1e}; "
        f"over d3 in {_range(cfg, 'd3_m')} m: {v3:.1e}; over θ̇4 in [-3, 3] rad/s: {v4:.1e} "
        f"(contact on the joint-4 axis, d_x = d_y = {nom['dx_m']:g}, {nom['dy_m']:g} m). The θ̇4 part "
        f"needs the contact on that axis: with d_x = {off * 1000:g} mm, Pn varies by "
        f"{100 * _relvar(o2['Pn']):.1f}% and γ by {np.ptp(o2['gamma'] / DEG):.1f} deg over the same θ̇4 range")
    # 5 μ (almost) no effect
    xs, P, g = _line(cfg, "mu")
    fP, fg = _random_fd(cfg, "mu", rng, n_rand)
    rvP, dg = _relvar(P), float(np.ptp(g))
    G = grids["fig2_11_12"]
    rev = float(np.mean(G["vt_post_m_s"] < 0))
    small = xs <= 0.3
    verdict = "holds" if rvP < 0.05 and dg < 1.0 else ("partly" if rvP < 0.2 and dg < 5 else "contradicted")
    add("μ has (almost) no effect on Pn or γ", verdict,
        f"μ = μ' in [{xs[0]:g}, {xs[-1]:g}] at the nominal point: Pn from {P.min():.4g} to {P.max():.4g} N s "
        f"({100 * rvP:.1f}% of its mean), γ from {g.min():.2f} to {g.max():.2f} deg ({dg:.2f} deg); for μ <= 0.3 "
        f"alone: Pn {100 * _relvar(P[small]):.1f}%, γ {np.ptp(g[small]):.2f} deg. Over {n_rand} random "
        f"configurations Pn increases with μ at {100 * fP:.0f}%, γ at {100 * fg:.0f}%. Reason: the "
        f"fixed-direction friction of Eqs 2.12-2.13 (P_t = μ P_n, P_t' = μ' P_n) turns the tangential "
        f"velocity; at {100 * rev:.0f}% of the (μ, α) grid it even reverses the sliding (v_t' < 0, γ > 90°), "
        "which Coulomb friction (sticking) would not do")

    def vd(f, fr):
        if f >= 0.999 and fr >= 0.95:
            return "holds"
        if f >= 0.999:
            return "holds at the nominal point, not in general"
        if f <= 0.001 and fr <= 0.05:
            return "contradicted"
        if f <= 0.001:
            return "contradicted at the nominal point, not everywhere"
        return "partly"

    # 6 higher e -> larger Pn ; 7 smaller α -> larger Pn ; 8 smaller e -> smaller γ
    G = grids["fig2_09_10"]
    _, _, Z = _grid(G, "e", "alpha_deg", "Pn_Ns")
    _, _, Zg = _grid(G, "e", "alpha_deg", "gamma_deg")
    _, _, Vt = _grid(G, "e", "alpha_deg", "vt_post_m_s")
    fe = _frac_sign(Z, 1, +1)
    fa = _frac_sign(Z, 0, -1)
    fge = _frac_sign(Zg, 1, +1)
    rP_e, rg_e = _random_fd(cfg, "e", rng, n_rand)
    rP_a, _ = _random_fd(cfg, "alpha_deg", rng, n_rand)
    add("higher e gives larger Pn", vd(fe, rP_e),
        f"Pn increases with e in {100 * fe:.1f}% of the steps of the (e, α) grid (Fig 2.9 analogue) and at "
        f"{100 * rP_e:.0f}% of {n_rand} random configurations (Pn ∝ 1 + e)")
    add("smaller chamfer angle gives larger Pn", vd(fa, 1 - rP_a),
        f"Pn decreases with α in {100 * fa:.1f}% of the steps of the (e, α) grid, from {Z[0].max():.4g} N s "
        f"at α = {G['alpha_deg'].min():g}° to {Z[-1].max():.4g} N s at {G['alpha_deg'].max():g}° (e = 1); "
        f"but only at {100 * (1 - rP_a):.0f}% of {n_rand} random configurations (θ2, θ4, φ, α, e)")
    rev_rows = np.unique(np.where(np.diff(Zg, axis=1) <= 0)[0])
    alph = np.unique(G["alpha_deg"])
    add("smaller e gives smaller γ", vd(fge, rg_e),
        f"γ increases with e in {100 * fge:.1f}% of the steps of the (e, α) grid (Fig 2.10 analogue) and at "
        f"{100 * rg_e:.0f}% of {n_rand} random configurations; γ(e = 0) = 0 wherever v_t' > 0. The "
        f"exceptions are the flat chamfers α <= {alph[rev_rows].max() if rev_rows.size else float('nan'):g}° "
        f"where friction (μ = {nom['mu']:g}) reverses the sliding (v_t' < 0 at "
        f"{100 * float(np.mean(Vt < 0)):.0f}% of the grid): there γ falls from 180° as e grows")
    # 9 smaller mass or length of links 1, 2 -> smaller Pn and γ
    for link in (1, 2):
        G = grids[f"fig2_{19 + 2 * link:02d}_{20 + 2 * link:02d}"]
        xv, yv = f"length_scale_{link}", f"mass_scale_{link}"
        _, _, Z = _grid(G, xv, yv, "Pn_Ns")
        _, _, Zg = _grid(G, xv, yv, "gamma_deg")
        fm_P, fm_g = _frac_sign(Z, 0, +1), _frac_sign(Zg, 0, +1)
        fl_P, fl_g = _frac_sign(Z, 1, +1), _frac_sign(Zg, 1, +1)
        rm_P, rm_g = _random_fd(cfg, yv, rng, n_rand)
        rl_P, rl_g = _random_fd(cfg, xv, rng, n_rand)
        figs = f"Figs 2.{19 + 2 * link}-2.{20 + 2 * link} analogues"
        add(f"smaller mass of link {link} gives smaller Pn and γ", vd(min(fm_P, fm_g), min(rm_P, rm_g)),
            f"over the (a{link}, m{link}) grid ({figs}) Pn increases with the link mass in {100 * fm_P:.0f}% "
            f"of steps, γ in {100 * fm_g:.0f}%; at {n_rand} random configurations Pn at {100 * rm_P:.0f}%, "
            f"γ at {100 * rm_g:.0f}% (where the impulse has no moment about the joints the mass has no effect)")
        add(f"smaller length of link {link} gives smaller Pn and γ", vd(min(fl_P, fl_g), min(rl_P, rl_g)),
            f"over the same grid Pn increases with a{link} in {100 * fl_P:.0f}% of steps, γ in {100 * fl_g:.0f}%; "
            f"at {n_rand} random configurations Pn at {100 * rl_P:.0f}%, γ at {100 * rl_g:.0f}%. "
            f"Pn(a{link} = {G[f'a{link}_m'].min():.3g} m) = {Z[:, 0].mean():.4g}, "
            f"Pn(a{link} = {G[f'a{link}_m'].max():.3g} m) = {Z[:, -1].mean():.4g} N s (mean over mass). With the "
            "masses held fixed a longer link is a longer lever: the effective mass at the tip, "
            "(link inertia)/a², falls, so our model gives the opposite trend")
    # 10 link-3 length and radius no effect
    xs, P, g = _line(cfg, "r3_m")
    c3 = {k: dict(v) for k, v in cfg.items()}
    A3 = []
    for a3 in (0.1, 0.5, 1.5):
        c3["robot"] = dict(cfg["robot"], a3_m=a3)
        A3.append(_line(c3, "e", n=3)[1][1])
    rv = _relvar(P)
    add("link-3 length and radius have no effect on Pn or γ",
        "holds" if _relvar(A3) < 1e-9 and rv < 0.01 else ("partly" if _relvar(A3) < 1e-9 else "contradicted"),
        f"a3 in [0.1, 1.5] m: Pn changes by {_relvar(A3):.1e} (exact: links 3-4 move along/about vertical "
        f"axes only, so their length enters nothing). r3 in {_range(cfg, 'r3_m')} m: Pn changes by "
        f"{100 * rv:.2f}% and γ by {np.ptp(g):.3f} deg (r3 enters only through the small spin inertia m3 r3²/2)")
    # 11 Pn linear in m3, γ falls
    xs, P, g = _line(cfg, "m3_kg")
    dev = _linear_dev(xs, P)
    fP = float(np.mean(np.diff(P) > 0))
    fg = float(np.mean(np.diff(g) < 0))
    rP, rg = _random_fd(cfg, "m3_kg", rng, n_rand)
    lin = dev < 0.01
    verdict = "holds" if lin and fP == 1 and fg == 1 else ("partly" if fP == 1 or fg == 1 else "contradicted")
    add("Pn grows linearly with m3 while γ falls", verdict,
        f"m3 in [{xs[0]:g}, {xs[-1]:g}] kg: Pn from {P[0]:.4g} to {P[-1]:.4g} N s, increasing at {100 * fP:.0f}% "
        f"of steps, max deviation from a straight line {100 * dev:.1f}% of its range "
        f"({'linear' if lin else ('not exactly linear, ' + ('concave' if np.mean(np.diff(P, 2)) < 0 else 'convex') + ': Pn = (1+e) v_n m_eff with m_eff the series combination of peg and arm')}); γ from "
        f"{g[0]:.2f} to {g[-1]:.2f} deg, falling at {100 * fg:.0f}% of steps. At {n_rand} random "
        f"configurations Pn rises with m3 at {100 * rP:.0f}%, γ falls at {100 * (1 - rg):.0f}%")
    # model check (not a paper claim): energy balance with the paper's friction law
    N = max(n_rand, 1000)
    th2 = rng.uniform(10, 170, N) * DEG * rng.choice([-1, 1], N)
    q = np.column_stack([np.zeros(N), th2, np.full(N, 0.2), rng.uniform(-math.pi, math.pi, N)])
    kwr = {"alpha_rad": rng.uniform(5, 85, N) * DEG, "phi_rad": rng.uniform(0, 2 * math.pi, N),
           "e": rng.uniform(0, 1, N), "dx_m": nom["dx_m"], "dy_m": nom["dy_m"],
           "params": dict(zip(PARAMETER_NAMES, ScaraParameters().replace(**cfg["robot"]).vector(), strict=True))}
    qd = np.array([0.0, 0.0, nom["insertion_speed_m_s"], 0.0])
    gains = {}
    for mu in (0.0, float(nom["mu"])):
        o = model.evaluate_batch(q, qd, mu=mu, mu_prime=mu, on_invalid="mask", **kwr)
        ok = o["status"] == 0
        rel = (o["K_post"][ok] - o["K_pre"][ok]) / o["K_pre"][ok]
        gains[mu] = (float(np.mean(rel > 1e-12)), float(rel.max()), float(np.mean(o["vt_post"][ok] < 0)))
    g0, g1 = gains[0.0], gains[float(nom["mu"])]
    add("(model check, not a paper claim) kinetic energy never increases for 0 <= e <= 1",
        "holds" if g1[0] == 0 else "holds for μ = 0 only",
        f"{N} random configurations (θ2, θ4, φ, α, e): with μ = 0 the energy rises at {100 * g0[0]:.1f}% "
        f"(largest relative change {g0[1]:+.1e}); with μ = μ' = {nom['mu']:g} it rises at {100 * g1[0]:.1f}% "
        f"(largest gain {100 * g1[1]:+.1f}%). The fixed-direction friction of Eqs 2.12-2.13 can do positive "
        f"work: along t' there is no sliding to oppose, and along t it reverses the sliding at {100 * g1[2]:.0f}% "
        "of the points")
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- run
def run(config: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the whole study; returns ``{"claims": DataFrame, "grids": {...}, "wall_time_s": s}``."""
    from tqdm.auto import tqdm

    t0 = time.perf_counter()
    cfg = _merge(config)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    backend = "c" if scara_impact_model().compile() else "sx"  # generated C when a compiler works
    grids: dict[str, pd.DataFrame] = {}
    for stem, (xv, yv) in tqdm(FIGURES.items(), desc="impact sweeps", disable=not progress):
        df = sweep(cfg, xv, yv)
        grids[stem] = df
        write_csv(df, out, stem)
        base = ScaraParameters().replace(**cfg["robot"])
        xcol, ycol = _axis_values(df, xv, base), _axis_values(df, yv, base)
        n1, n2 = int(stem[5:7]), int(stem[8:10])
        for num, col, zl in ((n1, "Pn_Ns", "normal impulse Pn (N s)"), (n2, "gamma_deg", "departure angle γ (deg)")):
            xs, ys, Z = _grid(df, xcol, ycol, col)
            fig, ax = new_figure()
            plot_map(xs, ys, Z, ax=ax, xlabel=_LABELS[xv] if xcol == xv else _LABELS[xv],
                     ylabel=_LABELS[yv], zlabel=zl,
                     title=f"Fig 2.{num} analogue (our model)")
            save_figure(fig, out, f"fig2_{num:02d}_{col.split('_')[0]}")
    claims = claims_table(cfg, grids)
    write_csv(claims, out, "claims", markdown=True)
    wall = time.perf_counter() - t0
    write_provenance(out, Provenance.stamp("study-impact", cfg | {"backend": backend},
                                           seeds={"claims": int(cfg["claims"]["seed"])}, wall_time_s=wall))
    return {"claims": claims, "grids": grids, "wall_time_s": wall, "backend": backend}


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/impact.py`` and ``pegvib-opt study-impact``."""
    from ._entry import study_main

    def summary(res) -> str:
        with pd.option_context("display.max_colwidth", 90, "display.width", 200):
            return res["claims"][["claim", "verdict"]].to_string(index=False)

    return study_main(
        argv, name="study-impact",
        description="Chapter-2 impact study (Figs 2.9-2.26, claims of Section 2.5).",
        default_config="studies/impact.toml", default_out="results/impact", run=run,
        summary=summary,
    )
