"""Workflow of ``make study-impact``: paper Section 2.5 end to end.

Config → library calls → tables and figures: two-parameter sweeps of the SCARA impact
model (:func:`~pegvib_opt.impact.sweeps.sweep_grid`; analogues of Figs 2.9–2.26, one
tidy CSV per pair of figures plus PNG + PDF per figure), the claims table
``claims.csv`` / ``claims.md`` (:func:`~pegvib_opt.impact.claims_check.impact_claims`,
the columns of :mod:`pegvib_opt.claims`) for every qualitative claim of Section 2.5
listed in PAPER-GUIDE.md, and ``provenance.json``. With ``[model] allow_energy_gain =
true`` (the default of this study: the paper's friction law as printed) the sweep tables
mark the points where the impact adds kinetic energy (column ``energy_gain``); with
``false`` the first such point stops the study with a ModelError.

Two impact laws (issue 26): ``[model] impact_law`` (``"paper"`` by default, the
reproduction rows) gives the figures and claims at the top of the output folder; with
``compare_laws = true`` (default) the other law's figures, sweep tables and claims go to
``<out>/<law>/`` and ``law_comparison.csv`` / ``.md`` says which claims flip, how the
nominal impact changes and where the min–max hole placement moves
(:mod:`pegvib_opt.impact.law_comparison`; the comparison runs Stronge's law with μ' = μ).
"""

from __future__ import annotations

import textwrap
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from .. import _validate as _v
from .._figures import new_figure, save_figure
from .._tables import write_csv
from ..claims import with_sensitivity
from ..impact.claims_check import impact_claims
from ..impact.configuration import ImpactConditions
from ..impact.law_comparison import law_comparison_table, placement_radius_optimum
from ..impact.phi_worst import verified_worst
from ..impact.placement import PlacementProblem
from ..impact.plots import plot_map
from ..impact.scara import scara_impact_model
from ..impact.sweeps import (
    SweepSetting,
    axis_column,
    grid_matrix,
    nominal_kwargs,
    sweep_grid,
)
from ..runs.provenance import Provenance, write_provenance
from ..schemas import study_defaults
from ..schemas.impact import ImpactSettings, settings
from ..units import DEG

__all__ = ["run", "main", "DEFAULT_CONFIG", "nominal_point", "setting", "FIGURES"]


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


def setting(cfg: Mapping[str, Any], impact_law: str | None = None) -> SweepSetting:
    """The :class:`SweepSetting` of a merged study configuration
    (:meth:`pegvib_opt.schemas.impact.ImpactSettings.setting`)."""
    return ImpactSettings.from_config(dict(cfg)).setting(impact_law)


def nominal_point(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """Keyword arguments of :meth:`ImpactModel.evaluate_batch` for the nominal point."""
    return nominal_kwargs(cfg["nominal"])


# what a title names as held fixed: (sweep variable it stands for, nominal key, label, unit)
_FIXED = (("alpha_deg", "alpha_deg", "α", "°"), ("e", "e", "e", ""), ("mu", "mu", "μ", ""),
          ("speed_m_s", "insertion_speed_m_s", "ḋ3", " m/s"), ("theta2_deg", "theta2_deg", "θ2", "°"),
          ("phi_deg", "phi_deg", "φ", "°"))
_SHORT = {"e": "e", "alpha_deg": "α", "mu": "μ",
          "speed_m_s": "ḋ3", "theta1_deg": "θ1", "theta2_deg": "θ2", "d3_m": "d3",
          "theta4_deg": "θ4", "length_scale_1": "link-1 length", "mass_scale_1": "link-1 mass",
          "length_scale_2": "link-2 length", "mass_scale_2": "link-2 mass",
          "r3_m": "link-3 radius", "m3_kg": "link-3 mass"}


def map_title(quantity: str, xv: str, yv: str, nominal: Mapping[str, Any], fig_no: int) -> str:
    """What is shown against what (thesis figure in parentheses), then the wrapped list of
    inputs held fixed at their nominal values (the other joints and the arm as in the
    study file: Table 2.2 by default)."""
    fixed = [f"{lab}\u00a0=\u00a0{nominal[key]:g}{unit.replace(' ', chr(0xa0))}"  # no break inside
             for var, key, lab, unit in _FIXED
             if var not in (xv, yv)]
    x, y = _SHORT[xv], _SHORT[yv]
    if x.split()[0] == y.split()[0] and x.startswith("link"):  # "link-1 length and mass"
        x, y = x, y.split(" ", 1)[1]
    first = f"{quantity} over {x} and {y} (Fig 2.{fig_no})"
    if len(first) > 48:  # one 3.5 in column at 8 pt: keep the symbol only
        first = f"{quantity.split()[-1]} over {x} and {y} (Fig 2.{fig_no})"
    return "\n".join([first, *textwrap.wrap("held fixed: " + ", ".join(fixed), 50)])


def _figures(df: pd.DataFrame, stem: str, xv: str, yv: str, out: Path,
             nominal: Mapping[str, Any]) -> None:
    xcol, ycol = axis_column(xv), axis_column(yv)
    n1, n2 = int(stem[5:7]), int(stem[8:10])
    for num, col, q, zl in ((n1, "Pn_Ns", "Normal impulse Pn", "normal impulse Pn (N s)"),
                            (n2, "gamma_deg", "Departure angle γ", "departure angle γ (deg)")):
        xs, ys, Z = grid_matrix(df, xcol, ycol, col)
        gain = grid_matrix(df, xcol, ycol, "energy_gain")[2].astype(bool) \
            if "energy_gain" in df else None
        fig, ax = new_figure(width="one", aspect=1.1 if gain is not None and gain.any() else 0.95)
        plot_map(xs, ys, Z, ax=ax, xlabel=_LABELS[xv], ylabel=_LABELS[yv], zlabel=zl,
                 title=map_title(q, xv, yv, nominal, num), energy_gain=gain)
        save_figure(fig, out, f"fig2_{num:02d}_{col.split('_')[0]}")


# ---------------------------------------------------------------------------- run
def _one_law(s: ImpactSettings, law: str, out: Path):
    """Sweeps, figures and claims of one impact law into ``out``."""
    from ..runs.log import advance, stage

    cfg = s.cfg
    st = s.setting(law)
    grids: dict[str, pd.DataFrame] = {}
    stage(f"sweeps and figures ({law})", total=len(FIGURES))
    for stem, (xv, yv) in FIGURES.items():
        grids[stem] = df = sweep_grid(st, xv, yv, cfg["grid"]["n"])
        write_csv(df, out, stem)
        _figures(df, stem, xv, yv, out, cfg["nominal"])
        advance()
    stage(f"claims ({law})")
    c = cfg["claims"]
    n_random = _v.positive_int("claims.n_random", c["n_random"])

    def claims_at(n: int) -> pd.DataFrame:
        return impact_claims(st, grids, seed=int(c["seed"]), n_random=n,
                             offset_m=float(c["offset_m"]),
                             theta1_dot_rad_s=float(c["theta1_dot_rad_s"])
                             ).frame(with_settings=True)

    # each verdict's stability: the same claims from half the random configurations
    claims = with_sensitivity(claims_at(n_random), claims_at(max(1, n_random // 2)))
    write_csv(claims, out, "claims", markdown=True)
    return grids, claims, st


def _nominal_impact(st: SweepSetting) -> dict[str, Any]:
    kw = nominal_kwargs(st.nominal)
    q, qd = kw.pop("q"), kw.pop("qd")
    if st.impact_law == "stronge":
        kw["mu_prime"] = None
    r = scara_impact_model().evaluate(q, qd, params=st.robot.vector(), allow_energy_gain=True,
                                      impact_law=st.impact_law, **kw)
    return {"Pn_Ns": r.Pn_Ns, "Pt_Ns": r.Pt_Ns, "Ptp_Ns": r.Ptp_Ns, "gamma_deg": r.gamma_deg,
            "energy_ratio": r.kinetic_energy_post_J / r.kinetic_energy_pre_J, "regime": r.regime}


def compare_laws(cfg, settings: Mapping[str, SweepSetting], claims: Mapping[str, pd.DataFrame]):
    """The ``law_comparison`` table (:func:`~pegvib_opt.impact.law_comparison.law_comparison_table`)."""
    n, cmp_ = cfg["nominal"], cfg["comparison"]
    placement: dict[str, dict] = {}
    for obj in ("Pn", "gamma"):
        placement[obj] = {}
        for law in ("paper", "stronge"):
            cond = ImpactConditions(e=n["e"], mu=n["mu"], mu_prime=None if law == "stronge" else n["mu_prime"],
                                    alpha_rad=n["alpha_deg"] * DEG, insertion_speed_m_s=n["insertion_speed_m_s"],
                                    params=settings[law].robot, allow_energy_gain=True, impact_law=law)
            placement[obj][law] = placement_radius_optimum(
                cond, objective=obj, n_radius=cmp_["n_radius"], n_phi=cmp_["n_phi"],
                theta2_min_deg=cmp_["theta2_min_deg"], n_check=cmp_["n_check"])
        # the paper's optimum judged by Stronge's law
        p = placement[obj]["paper"]
        cond = ImpactConditions(e=n["e"], mu=n["mu"], alpha_rad=n["alpha_deg"] * DEG,
                                insertion_speed_m_s=n["insertion_speed_m_s"], params=settings["stronge"].robot,
                                impact_law="stronge")
        prob = PlacementProblem(cond=cond, theta2_min_deg=cmp_["theta2_min_deg"], n_phi=cmp_["n_phi"], objective=obj)
        placement[obj]["paper_at_stronge"] = verified_worst(prob, p.theta2_rad, 0.0, n_check=cmp_["n_check"]).objective
    nominal = {law: _nominal_impact(settings[law]) for law in ("paper", "stronge")}
    return law_comparison_table(dict(claims), nominal, placement), placement


def run(config: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the whole study; returns ``{"claims": DataFrame, "grids": {...}, "wall_time_s": s}``
    (plus ``"laws"``: law → its claims, and ``"law_comparison"`` when both laws ran)."""
    t0 = time.perf_counter()
    s = settings(config)  # the schema's typed settings (frozen)
    cfg = s.cfg
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    backend = "c" if scara_impact_model().compile() else "sx"  # generated C when a compiler works
    from ..runs.log import plan, stage

    main_law = cfg["model"]["impact_law"]
    other = "stronge" if main_law == "paper" else "paper"
    laws_run = [main_law] + ([other] if cfg["model"]["compare_laws"] else [])
    plan([f"{what} ({law})" for law in laws_run for what in ("sweeps and figures", "claims")]
         + (["law comparison"] if len(laws_run) > 1 else []))
    grids, claims, st = _one_law(s, main_law, out)
    laws, by_law = {main_law: claims}, {main_law: st}
    comparison = None
    if cfg["model"]["compare_laws"]:
        _, laws[other], by_law[other] = _one_law(s, other, out / other)
        stage("law comparison")
        comparison, _ = compare_laws(cfg, by_law, laws)
        write_csv(comparison, out, "law_comparison", markdown=True)
    wall = time.perf_counter() - t0
    write_provenance(out, Provenance.stamp("study-impact", cfg | {"backend": backend},
                                           seeds={"claims": int(cfg["claims"]["seed"])}, wall_time_s=wall))
    return {"claims": claims, "grids": grids, "wall_time_s": wall, "backend": backend, "laws": laws,
            "law_comparison": comparison}


def check_config(cfg: Mapping[str, Any]) -> None:
    """Every check :func:`run` makes before its work (for ``check-config``)."""
    s = settings(cfg)
    s.setting()
    s.nominal_point()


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
