"""The qualitative claims of paper Section 2.5 (listed in PAPER-GUIDE.md) checked against
the SCARA impact model, one function per claim, written to a
:class:`~pegvib_opt.claims.ClaimsTable` (rule ``qualitative``: holds / partly /
contradicted, the evidence with its numbers in ``reason``).

Every function is pure given its arguments: the :class:`~.sweeps.SweepSetting`, the
2-D sweeps of the study (``grids``: figure stem → :func:`~.sweeps.sweep_grid` table),
a random generator (the draws are consumed in the order of :func:`impact_claims`, so a
seed gives the same table) and the number of random configurations.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..claims import ClaimsTable
from ..units import DEG
from .scara import PARAMETER_NAMES, scara_impact_model
from .sweeps import (
    SweepSetting,
    grid_matrix,
    line_sweep,
    nominal_kwargs,
    random_configurations,
    random_sensitivity,
)

__all__ = [
    "impact_claims",
    "energy_balance",
    "fraction_increasing",
    "linear_deviation",
    "relative_variation",
    "robustness_verdict",
    "GRIDS_NEEDED",
]

GRIDS_NEEDED = ("fig2_09_10", "fig2_11_12", "fig2_15_16", "fig2_17_18", "fig2_21_22", "fig2_23_24")
"""The 2-D sweeps :func:`impact_claims` reads (stems of the study's FIGURES)."""

_PAPER = "Section 2.5"


def fraction_increasing(Z: np.ndarray, axis: int, sign: int) -> float:
    """Fraction of the grid steps along ``axis`` where ``sign · ΔZ`` is positive (beyond
    1e-12 of max |Z|)."""
    d = np.diff(Z, axis=axis)
    scale = np.abs(Z).max()
    return float(np.mean(sign * d > 1e-12 * scale))


def linear_deviation(x, y) -> float:
    """Max |residual| of the least-squares line through (x, y), relative to the range of y."""
    A = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    return float(np.abs(A @ coef - y).max() / max(np.ptp(y), 1e-300))


def relative_variation(v) -> float:
    """Range of ``v`` over the mean of |v|."""
    v = np.asarray(v, float)
    return float(np.ptp(v) / max(np.abs(v).mean(), 1e-300))


def robustness_verdict(f_grid: float, f_random: float) -> str:
    """Verdict from the fraction of grid steps (around the nominal point) and of random
    configurations where the claimed trend holds."""
    if f_grid >= 0.999 and f_random >= 0.95:
        return "holds"
    if f_grid >= 0.999:
        return "holds at the nominal point, not in general"
    if f_grid <= 0.001 and f_random <= 0.05:
        return "contradicted"
    if f_grid <= 0.001:
        return "contradicted at the nominal point, not everywhere"
    return "partly"


def _row_spread(G: pd.DataFrame, xvar: str) -> float:
    _, _, Z = grid_matrix(G, xvar, "theta2_deg", "Pn_Ns")
    _, _, Zg = grid_matrix(G, xvar, "theta2_deg", "gamma_deg")
    return max(float(np.max(np.ptp(Z, axis=1) / Z.mean(axis=1))), float(np.max(np.ptp(Zg, axis=1))))


def _linear_claims(t: ClaimsTable, s: SweepSetting, w1: float) -> None:
    xs, P, _ = line_sweep(s, "e")
    dev = linear_deviation(xs, P)
    t.qualitative(
        "Pn is linear in e", verdict="holds" if dev < 1e-6 else "contradicted",
        paper=f"{_PAPER}, Figs 2.9-2.10", ours=f"max deviation from a line {dev:.1e} of the range",
        our_value=dev, unit="1 (of the range)",
        reason=f"e in [{xs[0]:g}, {xs[-1]:g}] at the nominal point: max deviation from a straight line "
               f"{dev:.1e} of the range; Pn(e=0) = {P[0]:.4g} N s, Pn(e=1) = {P[-1]:.4g} N s "
               f"(ratio {P[-1] / P[0]:.4f}: Pn ∝ (1 + e), affine, not proportional to e)")
    xs, P, g = line_sweep(s, "speed_m_s")
    dev = linear_deviation(xs, P)
    t.qualitative(
        "Pn is linear in the insertion speed", verdict="holds" if dev < 1e-6 else "contradicted",
        paper=f"{_PAPER}, Figs 2.13-2.14", ours=f"max deviation from a line {dev:.1e} of the range",
        our_value=dev, unit="1 (of the range)",
        reason=f"ḋ3 in [{xs[0]:g}, {xs[-1]:g}] m/s: max deviation from a line {dev:.1e} of the range; "
               f"Pn/ḋ3 = {P[0] / xs[0]:.5g} … {P[-1] / xs[-1]:.5g} N s per m/s")
    spread = float(np.ptp(g))
    _, _, g2 = line_sweep(s.with_nominal(theta1_dot_rad_s=w1), "speed_m_s")
    t.qualitative(
        "γ does not depend on the insertion speed", verdict="holds" if spread < 1e-9 else "contradicted",
        paper=f"{_PAPER}, Fig 2.14", ours=f"γ spans {spread:.1e} deg (other joints at rest)",
        our_value=spread, unit="deg",
        reason=f"with the other joints at rest γ spans {spread:.1e} deg over ḋ3 in [{xs[0]:g}, {xs[-1]:g}] m/s "
               f"(γ = {g[0]:.4f} deg). Holds only because the pre-impact velocity is purely ḋ3: with "
               f"θ̇1 = {w1:g} rad/s γ varies from {g2.min():.2f} to {g2.max():.2f} deg")


def _invariance_claim(t: ClaimsTable, s: SweepSetting, grids: Mapping[str, pd.DataFrame],
                      off: float) -> None:
    v1 = _row_spread(grids["fig2_15_16"], "theta1_deg")
    v3 = _row_spread(grids["fig2_17_18"], "d3_m")
    w4 = np.linspace(-3, 3, 31)
    model = scara_impact_model()
    kw = nominal_kwargs(s.nominal)
    qd4 = np.tile(kw["qd"], (w4.size, 1))
    qd4[:, 3] = w4
    params = dict(zip(PARAMETER_NAMES, s.robot.vector(), strict=True))
    common = {k: kw[k] for k in ("alpha_rad", "phi_rad", "e", "mu", "mu_prime")}
    common["allow_energy_gain"] = s.allow_energy_gain
    common["impact_law"] = s.impact_law
    o = model.evaluate_batch(kw["q"], qd4, dx_m=kw["dx_m"], dy_m=kw["dy_m"], params=params, **common)
    v4 = max(relative_variation(o["Pn"]), float(np.ptp(o["gamma"] / DEG)))
    o2 = model.evaluate_batch(kw["q"], qd4, dx_m=off, dy_m=0.0, params=params, **common)
    worst = max(v1, v3, v4)
    nom = s.nominal
    t.qualitative(
        "θ1, d3 and θ̇4 affect neither Pn nor γ", verdict="holds" if worst < 1e-9 else "contradicted",
        paper=f"{_PAPER}, Figs 2.15-2.20", ours=f"largest change {worst:.1e} (contact on the joint-4 axis)",
        our_value=worst, unit="1 (relative Pn) or deg",
        reason=f"largest relative change of Pn (or change of γ in deg) over θ1 in [-180, 180] deg: {v1:.1e}; "
               f"over d3 in {list(s.range('d3_m'))} m: {v3:.1e}; over θ̇4 in [-3, 3] rad/s: {v4:.1e} "
               f"(contact on the joint-4 axis, d_x = d_y = {nom['dx_m']:g}, {nom['dy_m']:g} m). The θ̇4 part "
               f"needs the contact on that axis: with d_x = {off * 1000:g} mm, Pn varies by "
               f"{100 * relative_variation(o2['Pn']):.1f}% and γ by {np.ptp(o2['gamma'] / DEG):.1f} deg over "
               "the same θ̇4 range")


def _friction_claim(t: ClaimsTable, s: SweepSetting, grids, rng, n_rand: int) -> None:
    xs, P, g = line_sweep(s, "mu")
    fP, fg = random_sensitivity(s, "mu", rng, n_rand)
    rvP, dg = relative_variation(P), float(np.ptp(g))
    rev = float(np.mean(grids["fig2_11_12"]["vt_post_m_s"] < 0))
    small = xs <= 0.3
    verdict = "holds" if rvP < 0.05 and dg < 1.0 else ("partly" if rvP < 0.2 and dg < 5 else "contradicted")
    t.qualitative(
        "μ has (almost) no effect on Pn or γ", verdict=verdict, paper=f"{_PAPER}, Figs 2.11-2.12",
        ours=f"Pn varies by {100 * rvP:.1f}%, γ by {dg:.2f} deg over μ in [{xs[0]:g}, {xs[-1]:g}]",
        our_value=dg, unit="deg",
        reason=f"μ = μ' in [{xs[0]:g}, {xs[-1]:g}] at the nominal point: Pn from {P.min():.4g} to {P.max():.4g} N s "
               f"({100 * rvP:.1f}% of its mean), γ from {g.min():.2f} to {g.max():.2f} deg ({dg:.2f} deg); for "
               f"μ <= 0.3 alone: Pn {100 * relative_variation(P[small]):.1f}%, γ {np.ptp(g[small]):.2f} deg. Over "
               f"{n_rand} random configurations Pn increases with μ at {100 * fP:.0f}%, γ at {100 * fg:.0f}%. "
               + (f"Reason: the fixed-direction friction of Eqs 2.12-2.13 (P_t = μ P_n, P_t' = μ' P_n) turns the "
                  f"tangential velocity; at {100 * rev:.0f}% of the (μ, α) grid it even reverses the sliding "
                  "(v_t' < 0, γ > 90°), which Coulomb friction (sticking) would not do"
                  if s.impact_law == "paper" else
                  f"Stronge's stick-slip law: friction opposes the current slip and stops at sticking; "
                  f"v_t' < 0 (the tip leaving up the slope) at {100 * rev:.0f}% of the (μ, α) grid"))


def _restitution_chamfer_claims(t: ClaimsTable, s: SweepSetting, grids, rng, n_rand: int) -> None:
    G = grids["fig2_09_10"]
    _, _, Z = grid_matrix(G, "e", "alpha_deg", "Pn_Ns")
    _, _, Zg = grid_matrix(G, "e", "alpha_deg", "gamma_deg")
    _, _, Vt = grid_matrix(G, "e", "alpha_deg", "vt_post_m_s")
    fe, fa, fge = fraction_increasing(Z, 1, +1), fraction_increasing(Z, 0, -1), fraction_increasing(Zg, 1, +1)
    rP_e, rg_e = random_sensitivity(s, "e", rng, n_rand)
    rP_a, _ = random_sensitivity(s, "alpha_deg", rng, n_rand)
    t.qualitative(
        "higher e gives larger Pn", verdict=robustness_verdict(fe, rP_e), paper=f"{_PAPER}, Fig 2.9",
        ours=f"Pn rises with e at {100 * fe:.1f}% of grid steps, {100 * rP_e:.0f}% of random configurations",
        our_value=100 * rP_e, unit="% of random configurations",
        reason=f"Pn increases with e in {100 * fe:.1f}% of the steps of the (e, α) grid (Fig 2.9 analogue) and "
               f"at {100 * rP_e:.0f}% of {n_rand} random configurations (Pn ∝ 1 + e)")
    t.qualitative(
        "smaller chamfer angle gives larger Pn", verdict=robustness_verdict(fa, 1 - rP_a),
        paper=f"{_PAPER}, Fig 2.9",
        ours=f"Pn falls with α at {100 * fa:.1f}% of grid steps, {100 * (1 - rP_a):.0f}% of random configurations",
        our_value=100 * (1 - rP_a), unit="% of random configurations",
        reason=f"Pn decreases with α in {100 * fa:.1f}% of the steps of the (e, α) grid, from {Z[0].max():.4g} N s "
               f"at α = {G['alpha_deg'].min():g}° to {Z[-1].max():.4g} N s at {G['alpha_deg'].max():g}° (e = 1); "
               f"but only at {100 * (1 - rP_a):.0f}% of {n_rand} random configurations (θ2, θ4, φ, α, e)")
    rev_rows = np.unique(np.where(np.diff(Zg, axis=1) <= 0)[0])
    alph = np.unique(G["alpha_deg"])
    t.qualitative(
        "smaller e gives smaller γ", verdict=robustness_verdict(fge, rg_e), paper=f"{_PAPER}, Fig 2.10",
        ours=f"γ rises with e at {100 * fge:.1f}% of grid steps, {100 * rg_e:.0f}% of random configurations",
        our_value=100 * rg_e, unit="% of random configurations",
        reason=f"γ increases with e in {100 * fge:.1f}% of the steps of the (e, α) grid (Fig 2.10 analogue) and "
               f"at {100 * rg_e:.0f}% of {n_rand} random configurations; γ(e = 0) = 0 wherever v_t' > 0. The "
               f"exceptions are the flat chamfers α <= {alph[rev_rows].max() if rev_rows.size else float('nan'):g}° "
               f"where friction (μ = {s.nominal['mu']:g}) reverses the sliding (v_t' < 0 at "
               f"{100 * float(np.mean(Vt < 0)):.0f}% of the grid): there γ falls from 180° as e grows")


def _link_claims(t: ClaimsTable, s: SweepSetting, grids, rng, n_rand: int, link: int) -> None:
    G = grids[f"fig2_{19 + 2 * link:02d}_{20 + 2 * link:02d}"]
    xv, yv = f"length_scale_{link}", f"mass_scale_{link}"
    _, _, Z = grid_matrix(G, xv, yv, "Pn_Ns")
    _, _, Zg = grid_matrix(G, xv, yv, "gamma_deg")
    fm_P, fm_g = fraction_increasing(Z, 0, +1), fraction_increasing(Zg, 0, +1)
    fl_P, fl_g = fraction_increasing(Z, 1, +1), fraction_increasing(Zg, 1, +1)
    rm_P, rm_g = random_sensitivity(s, yv, rng, n_rand)
    rl_P, rl_g = random_sensitivity(s, xv, rng, n_rand)
    figs = f"Figs 2.{19 + 2 * link}-2.{20 + 2 * link} analogues"
    paper = f"{_PAPER}, Figs 2.{19 + 2 * link}-2.{20 + 2 * link}"
    t.qualitative(
        f"smaller mass of link {link} gives smaller Pn and γ", verdict=robustness_verdict(min(fm_P, fm_g), min(rm_P, rm_g)),
        paper=paper, ours=f"both rise with the mass at {100 * min(rm_P, rm_g):.0f}% of random configurations",
        our_value=100 * min(rm_P, rm_g), unit="% of random configurations",
        reason=f"over the (a{link}, m{link}) grid ({figs}) Pn increases with the link mass in {100 * fm_P:.0f}% "
               f"of steps, γ in {100 * fm_g:.0f}%; at {n_rand} random configurations Pn at {100 * rm_P:.0f}%, "
               f"γ at {100 * rm_g:.0f}% (where the impulse has no moment about the joints the mass has no effect)")
    t.qualitative(
        f"smaller length of link {link} gives smaller Pn and γ",
        verdict=robustness_verdict(min(fl_P, fl_g), min(rl_P, rl_g)), paper=paper,
        ours=f"both rise with a{link} at {100 * min(rl_P, rl_g):.0f}% of random configurations",
        our_value=100 * min(rl_P, rl_g), unit="% of random configurations",
        reason=f"over the same grid Pn increases with a{link} in {100 * fl_P:.0f}% of steps, γ in "
               f"{100 * fl_g:.0f}%; at {n_rand} random configurations Pn at {100 * rl_P:.0f}%, γ at "
               f"{100 * rl_g:.0f}%. Pn(a{link} = {G[f'a{link}_m'].min():.3g} m) = {Z[:, 0].mean():.4g}, "
               f"Pn(a{link} = {G[f'a{link}_m'].max():.3g} m) = {Z[:, -1].mean():.4g} N s (mean over mass). With "
               "the masses held fixed a longer link is a longer lever: the effective mass at the tip, "
               "(link inertia)/a², falls, so our model gives the opposite trend")


def _link3_claims(t: ClaimsTable, s: SweepSetting, rng, n_rand: int) -> None:
    _, P, g = line_sweep(s, "r3_m")
    A3 = [line_sweep(s.with_robot(a3_m=a3), "e", n=3)[1][1] for a3 in (0.1, 0.5, 1.5)]
    rv, ra3 = relative_variation(P), relative_variation(A3)
    t.qualitative(
        "link-3 length and radius have no effect on Pn or γ",
        verdict="holds" if ra3 < 1e-9 and rv < 0.01 else ("partly" if ra3 < 1e-9 else "contradicted"),
        paper=f"{_PAPER}, Figs 2.25-2.26", ours=f"a3: {ra3:.1e}; r3: Pn {100 * rv:.2f}%",
        our_value=100 * rv, unit="% change of Pn over the r3 range",
        reason=f"a3 in [0.1, 1.5] m: Pn changes by {ra3:.1e} (exact: links 3-4 move along/about vertical "
               f"axes only, so their length enters nothing). r3 in {list(s.range('r3_m'))} m: Pn changes by "
               f"{100 * rv:.2f}% and γ by {np.ptp(g):.3f} deg (r3 enters only through the small spin inertia "
               "m3 r3²/2)")
    xs, P, g = line_sweep(s, "m3_kg")
    dev = linear_deviation(xs, P)
    fP, fg = float(np.mean(np.diff(P) > 0)), float(np.mean(np.diff(g) < 0))
    rP, rg = random_sensitivity(s, "m3_kg", rng, n_rand)
    lin = dev < 0.01
    verdict = "holds" if lin and fP == 1 and fg == 1 else ("partly" if fP == 1 or fg == 1 else "contradicted")
    shape = ("linear" if lin else "not exactly linear, "
             + ("concave" if np.mean(np.diff(P, 2)) < 0 else "convex")
             + ": Pn = (1+e) v_n m_eff with m_eff the series combination of peg and arm")
    t.qualitative(
        "Pn grows linearly with m3 while γ falls", verdict=verdict, paper=f"{_PAPER}, Figs 2.25-2.26",
        ours=f"Pn rises at {100 * fP:.0f}% of steps, {100 * dev:.1f}% off a line; γ falls at {100 * fg:.0f}%",
        our_value=100 * dev, unit="% of the range (deviation from a line)",
        reason=f"m3 in [{xs[0]:g}, {xs[-1]:g}] kg: Pn from {P[0]:.4g} to {P[-1]:.4g} N s, increasing at "
               f"{100 * fP:.0f}% of steps, max deviation from a straight line {100 * dev:.1f}% of its range "
               f"({shape}); γ from {g[0]:.2f} to {g[-1]:.2f} deg, falling at {100 * fg:.0f}% of steps. At "
               f"{n_rand} random configurations Pn rises with m3 at {100 * rP:.0f}%, γ falls at "
               f"{100 * (1 - rg):.0f}%")


def energy_balance(s: SweepSetting, q, qd, kw: Mapping, mu: float) -> tuple[float, float, float]:
    """At the configurations ``q`` (N×4), pre-impact velocities ``qd`` and the batch
    arguments ``kw`` (alpha_rad, phi_rad, e, dx_m, dy_m), with μ = μ' = ``mu``: (share of
    valid points where the kinetic energy rises by more than 1e-12 relative, largest
    relative gain (K' − K)/K, share with v_t' < 0). Invalid points are left out; energy
    gains are measured, not refused (``allow_energy_gain=True``)."""
    params = dict(zip(PARAMETER_NAMES, s.robot.vector(), strict=True))
    o = scara_impact_model().evaluate_batch(q, qd, mu=mu, mu_prime=mu, on_invalid="mask",
                                            params=params, allow_energy_gain=True,
                                            impact_law=s.impact_law, **kw)
    ok = o["status"] == 0
    rel = (o["K_post"][ok] - o["K_pre"][ok]) / o["K_pre"][ok]
    return float(np.mean(rel > 1e-12)), float(rel.max()), float(np.mean(o["vt_post"][ok] < 0))


def _energy_claim(t: ClaimsTable, s: SweepSetting, rng, n_rand: int) -> None:
    nom, N = s.nominal, max(n_rand, 1000)
    r = random_configurations(rng, N, alpha_deg=(5.0, 85.0), e=(0.0, 1.0))
    kw = {"alpha_rad": r["alpha_rad"], "phi_rad": r["phi_rad"], "e": r["e"],
          "dx_m": nom["dx_m"], "dy_m": nom["dy_m"]}
    qd = np.array([0.0, 0.0, nom["insertion_speed_m_s"], 0.0])
    g0 = energy_balance(s, r["q"], qd, kw, 0.0)
    g1 = energy_balance(s, r["q"], qd, kw, float(nom["mu"]))
    t.qualitative(
        "(model check, not a paper claim) kinetic energy never increases for 0 <= e <= 1",
        verdict="holds" if g1[0] == 0 else "holds for μ = 0 only", paper="(physics, not in the paper)",
        ours=f"rises at {100 * g1[0]:.1f}% of configurations at μ = {nom['mu']:g}, by up to {100 * g1[1]:+.1f}%",
        our_value=100 * g1[1], unit="% (largest relative gain of kinetic energy)",
        reason=f"{N} random configurations (θ2, θ4, φ, α, e): with μ = 0 the energy rises at {100 * g0[0]:.1f}% "
               f"(largest relative change {g0[1]:+.1e}); with μ = μ' = {nom['mu']:g} it rises at "
               f"{100 * g1[0]:.1f}% (largest relative change {100 * g1[1]:+.3g}%). "
               + ("The fixed-direction friction of Eqs "
                  f"2.12-2.13 can do positive work: along t' there is no sliding to oppose, and along t it "
                  f"reverses the sliding at {100 * g1[2]:.0f}% of the points" if s.impact_law == "paper" else
                  "Stronge's law: friction opposes the current slip and the normal impulse returns only "
                  "e² of its compression work, so no configuration can gain energy"))


def impact_claims(setting: SweepSetting, grids: Mapping[str, pd.DataFrame], *, seed: int,
                  n_random: int, offset_m: float = 0.02, theta1_dot_rad_s: float = 0.1) -> ClaimsTable:
    """One row per Section 2.5 claim, in the paper's order, plus the energy check. The
    claims are about the paper's model, friction law included: with
    ``setting.allow_energy_gain`` False a sweep that meets an energy gain raises.
    ``grids`` must hold :data:`GRIDS_NEEDED`; ``n_random`` random configurations test
    each trend beyond the nominal point; ``theta1_dot_rad_s`` is the pre-impact θ̇1 that
    shows when γ starts to depend on the speed, ``offset_m`` the contact offset that
    shows when θ̇4 starts to matter."""
    missing = [k for k in GRIDS_NEEDED if k not in grids]
    if missing:
        raise KeyError(f"impact_claims needs the sweeps {missing}")
    rng = np.random.default_rng(int(seed))
    t = ClaimsTable()
    _linear_claims(t, setting, float(theta1_dot_rad_s))
    _invariance_claim(t, setting, grids, float(offset_m))
    start = len(t.rows)  # the rows below rest on the random configurations
    _friction_claim(t, setting, grids, rng, n_random)
    _restitution_chamfer_claims(t, setting, grids, rng, n_random)
    for link in (1, 2):
        _link_claims(t, setting, grids, rng, n_random, link)
    _link3_claims(t, setting, rng, n_random)
    _energy_claim(t, setting, rng, n_random)
    t.rest_on(f"{n_random} random configurations (seed {int(seed)})", start)
    return t

