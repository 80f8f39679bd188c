"""Workflow of ``make optimise-placement``: IPOPT configuration / chamfer optimisation,
Pareto fronts of Pn against γ, and min–max hole placement with workspace maps.

Every optimum is written beside the best point of a dense grid of the same objective
(column ``nlp_no_worse_than_grid``). The placement optimum's worst case over φ is the
verified one (:func:`~pegvib_opt.impact.placement.optimise_placement`: exchange-method
refinement when ``refine = true``, dense check on ``check_n_phi`` angles plus a zoom),
compared with the verified worst case at the grid's best point. With
``allow_energy_gain = true`` (the paper's friction law as printed) every table marks the
points where the impact adds kinetic energy (``energy_gain``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from .. import _validate as _v
from .._figures import new_figure, save_figure
from .._tables import write_csv
from ..errors import ParameterError
from ..impact.configuration import (
    ConfigurationBounds,
    ImpactConditions,
    configuration_grid,
    grid_best,
    objective_unit,
    optimise_configuration,
    pareto_front,
)
from ..impact.phi_worst import verified_worst
from ..impact.placement import (
    PlacementProblem,
    optimise_placement,
    placement_grid,
    placement_map,
)
from ..impact.plots import plot_pareto, plot_workspace_map
from ..impact.scara import scara_impact_model
from ..runs.provenance import Provenance, write_provenance
from ..schemas import study_defaults
from ..schemas.placement import PlacementSettings, settings
from ..units import DEG

__all__ = ["run", "main", "DEFAULT_CONFIG"]


#: Every key of the study file with its default (from the schema, pegvib_opt/schemas/).
DEFAULT_CONFIG: dict[str, Any] = study_defaults("placement")


def configuration_study(cfg, cond, out: Path, progress: bool):
    from ..runs.log import track

    c = cfg["configuration"]
    bounds = ConfigurationBounds(tuple(c["theta2_deg"]), tuple(c["theta4_deg"]), tuple(c["alpha_deg"]))
    grid = configuration_grid(cond, bounds, n=_v.positive_int("grid_n", c["grid_n"]))
    gref = c["gamma_ref_deg"] * DEG
    rows = []
    for obj in track(c["objectives"], "configuration NLPs", show=progress):
        o = optimise_configuration(cond, bounds, objective=obj, weight=c["weight"], n_starts=c["n_starts"],
                                   seed=c["seed"], Pn_ref_Ns=c["Pn_ref_Ns"], gamma_ref_rad=gref)
        gb = grid_best(grid, obj, weight=c["weight"], Pn_ref_Ns=c["Pn_ref_Ns"], gamma_ref_rad=gref)
        # objective_value and grid_best are in the objective's own unit
        rows.append({"objective": obj, "objective_unit": objective_unit(obj), **o.to_dict(), **gb,
                     "nlp_no_worse_than_grid": bool(o.objective_value <= gb["grid_best"] * (1 + 1e-9))})
    optima = pd.DataFrame(rows)
    write_csv(optima, out, "configuration_optima", markdown=True)
    fronts = []
    fa = c["pareto_fixed_alpha_deg"]
    specs = [("free_alpha", bounds)]
    if fa is not None:
        specs.append((f"alpha_{fa:g}deg", ConfigurationBounds(bounds.theta2_deg, bounds.theta4_deg, (fa - 1e-6, fa + 1e-6))))
    for name, b in specs:
        f = pareto_front(cond, b, n_points=c["pareto_points"], n_starts=max(2, c["n_starts"] // 2), seed=c["seed"])
        f.insert(0, "front", name)
        fronts.append(f)
    fronts = pd.concat(fronts, ignore_index=True)
    write_csv(fronts, out, "pareto_front", markdown=True)
    fig, ax = new_figure(1, len(specs), width="one" if len(specs) == 1 else "two", aspect=1.1,
                         squeeze=False)
    for a, (name, b) in zip(ax[0], specs, strict=False):
        g = configuration_grid(cond, b, n=c["grid_n"]) if name != "free_alpha" else grid
        f = fronts[fronts.front == name]
        what = ("arm and chamfer angle α free" if name == "free_alpha"
                else f"chamfer angle fixed at α = {fa:g}°")
        plot_pareto(f.Pn_Ns, f.gamma_deg, ax=a, grid_pn=g.Pn_Ns, grid_gamma_deg=g.gamma_deg,
                    grid_label="grid (θ2, θ4, α)" if name == "free_alpha" else "grid (θ2, θ4)",
                    title=f"Pn against γ, {what}\n(φ = {cond.phi_rad / DEG:g}°, e = {cond.e:g}, "
                          f"μ = {cond.mu:g}; {len(f)} non-dominated point{'' if len(f) == 1 else 's'})")
    save_figure(fig, out, "pareto_front")
    return optima, fronts


def _map_title(obj: str, cond: ImpactConditions) -> str:
    """What a workspace map shows and what is held fixed, in words (no config keys)."""
    off = math.hypot(cond.dx_m, cond.dy_m)
    where = ("contact on the joint-4 axis" if off == 0 else
             f"contact {1000 * off:g} mm off the joint-4 axis")
    q = "Pn" if obj == "Pn" else "γ"
    # three short lines: the equal-aspect map is narrower than the figure
    return (f"Worst-case {q} over φ by hole position\n(best θ4 and elbow, "
            f"α = {cond.alpha_rad / DEG:g}°,\n{where})")


def placement_study(ps: PlacementSettings, out: Path, progress: bool):
    from ..runs.log import track

    cfg = ps.cfg
    p = cfg["placement"]
    rows, starts = [], []
    for scen, over in track(cfg["scenarios"].items(), "placement scenarios", show=progress):
        cond = ps.scenario(over)
        base = PlacementProblem(cond=cond, x_range_m=tuple(p["x_range_m"]), y_range_m=tuple(p["y_range_m"]),
                                theta2_min_deg=p["theta2_min_deg"], n_phi=p["n_phi"])
        grid = placement_grid(base, n_xy=p["map_n_xy"], n_theta4=p["map_n_theta4"])
        write_csv(grid, out, f"placement_grid_{scen}")
        prm = cond.params
        for obj in p["objectives"]:
            prob = PlacementProblem(cond=cond, x_range_m=base.x_range_m, y_range_m=base.y_range_m,
                                    theta2_min_deg=base.theta2_min_deg, n_phi=base.n_phi, objective=obj)
            n_check = _v.positive_int("placement.check_n_phi", p["check_n_phi"])
            col = {"Pn": "worst_Pn_Ns", "gamma": "worst_gamma_deg"}.get(obj)
            if col is None:
                raise ParameterError(f"placement.objectives: only 'Pn' and 'gamma' have maps (got {obj!r})")
            scale = 1.0 if obj == "Pn" else DEG
            gbest = grid.loc[grid[col].idxmin()]
            opt = optimise_placement(prob, n_starts=p["n_starts"], seed=p["seed"], refine=p["refine"],
                                     n_check=n_check, extra_starts=[(gbest.x_m, gbest.y_m, gbest.theta4_deg * DEG,
                                                                     int(gbest.branch))])
            # both sides verified over the continuous φ: the NLP optimum against the grid's best point
            gv = verified_worst(prob, gbest.theta2_deg * DEG, gbest.theta4_deg * DEG, n_check=n_check)
            rows.append({"scenario": scen, "objective": obj, "objective_unit": objective_unit(obj),
                         "dx_m": cond.dx_m, "dy_m": cond.dy_m, **opt.to_dict(),
                         f"grid_best_sampled_{prob.n_phi}_phi": float(gbest[col]) * scale,
                         "grid_best": gv.objective, "grid_best_x_m": gbest.x_m,
                         "grid_best_y_m": gbest.y_m, "grid_best_theta4_deg": gbest.theta4_deg,
                         "grid_best_branch": int(gbest.branch),
                         "nlp_no_worse_than_grid": bool(opt.worst_objective <= gv.objective * (1 + 1e-9))})
            s = opt.starts.copy()
            s.insert(0, "objective", obj)
            s.insert(0, "scenario", scen)
            starts.append(s)
            # map: best achievable (over θ4 and branch) worst case at each hole position
            xs, ys, Z = placement_map(grid, col)
            fig, ax = new_figure(width="one", aspect=1.1)
            label = "worst-case Pn over φ (N s)" if obj == "Pn" else "worst-case γ over φ (deg)"
            plot_workspace_map(xs, ys, Z, optimum=(opt.x_m, opt.y_m), ax=ax, r_in=abs(prm.a1_m - prm.a2_m),
                               r_out=prm.a1_m + prm.a2_m, zlabel=label,
                               title=_map_title(obj, cond))
            save_figure(fig, out, f"placement_map_{scen}_{obj}")
    optima = pd.DataFrame(rows)
    write_csv(optima, out, "placement_optima", markdown=True)
    write_csv(pd.concat(starts, ignore_index=True), out, "placement_starts")
    return optima


def run(config: Mapping[str, Any], out_dir: str | Path, *, progress: bool = True) -> dict[str, Any]:
    """Run the optimisation study; returns the optima tables and the wall time."""
    t0 = time.perf_counter()
    s = settings(config)  # the schema's typed settings (frozen); refuses Stronge's law
    cfg, cond = s.cfg, s.cond
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    backend = "c" if scara_impact_model().compile() else "sx"  # grids; the NLPs use the SX graph
    from ..runs.log import plan, stage

    plan(["configuration", "placement"])
    stage("configuration")
    conf, fronts = configuration_study(cfg, cond, out, progress)
    stage("placement")
    place = placement_study(s, out, progress)
    wall = time.perf_counter() - t0
    write_provenance(out, Provenance.stamp("optimise-placement", cfg | {"backend": backend},
                                           seeds={"configuration": int(cfg["configuration"]["seed"]),
                                                  "placement": int(cfg["placement"]["seed"])},
                                           wall_time_s=wall))
    return {"configuration": conf, "pareto": fronts, "placement": place, "wall_time_s": wall}


def check_config(cfg: Mapping[str, Any]) -> None:
    """Every check :func:`run` makes before its work (for ``check-config``)."""
    settings(cfg)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``studies/placement.py`` and ``pegvib-opt optimise-placement``."""
    from ._entry import study_main

    def summary(res) -> str:
        with pd.option_context("display.width", 200, "display.max_columns", 30):
            conf = res["configuration"][["objective", "theta2_deg", "theta4_deg", "alpha_deg",
                                         "Pn_Ns", "gamma_deg", "grid_best",
                                         "nlp_no_worse_than_grid"]].to_string(index=False)
            place = res["placement"][["scenario", "objective", "x_m", "y_m", "theta2_deg",
                                      "theta4_deg", "worst_objective", "grid_best",
                                      "nlp_no_worse_than_grid", "solve_time_s"]].to_string(index=False)
        return conf + "\n" + place

    return study_main(
        argv, name="optimise-placement",
        description="Chapter-2 optimisation: configuration, chamfer, hole placement (IPOPT).",
        default_config="studies/placement.toml", default_out="results/placement", run=run,
        summary=summary,
    )
