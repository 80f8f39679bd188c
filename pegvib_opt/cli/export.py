"""CLI: ``pegvib-opt export-path`` — write a search path as a trajectory the robot can
run (``path.csv``, ``path.json``, ``path.script`` in ``--out``; see
:mod:`pegvib_opt.paths.export`).

The design is, in order of precedence: the family's defaults under the default limits
(Example 1: U/T = 3.516, Table 3.1 parts, the paper's bench), a study's best design of
that family (``--from-study DIR``: its ``best_designs.json``), then each
``--param NAME=VALUE`` (SI constructor keywords, e.g. ``pitch_m=0.003``,
``mode=angular``). A study folder is untrusted input: its JSON is parsed with bounds,
every value goes through the families' own checks, and no name in it names a file —
the three output files have fixed names inside ``--out``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from .._args import PATH_FAMILIES
from ._common import emit

_MAX_STUDY_JSON = 20_000_000
_DEFAULT_RATIO = 3.516
_DEFAULTS = {"spiral": lambda t: {"pitch_m": t}, "raster": lambda t: {"spacing_m": t},
             "lissajous": lambda t: {}, "waypoints": lambda t: {}}


def _value(text: str):
    low = text.strip().lower()
    if low in ("none", "null"):
        return None
    try:
        return float(text)
    except ValueError:
        return text


def _params(pairs) -> dict[str, Any]:
    from ..errors import ParameterError

    out: dict[str, Any] = {}
    for p in pairs or []:
        if "=" not in p:
            raise ParameterError(f"--param must be NAME=VALUE (got {p!r})")
        k, v = p.split("=", 1)
        k = k.strip()
        if not k.isidentifier():
            raise ParameterError(f"--param name must be an identifier (got {k!r})")
        out[k] = _value(v)
    return out


def _reject_constant(c):
    from ..errors import ParameterError

    raise ParameterError(f"best_designs.json must be strict JSON (got {c})")


def _from_study(folder: str, family: str, limits_name: str | None, ratio: float | None):
    """The chosen entry of ``folder/best_designs.json`` (validated later by the caller)."""
    from ..errors import ParameterError

    f = Path(folder) / "best_designs.json"
    if not f.is_file():
        raise ParameterError(f"--from-study: {str(f)!r} does not exist (run the strategies "
                             "study into that folder first)")
    if f.stat().st_size > _MAX_STUDY_JSON:
        raise ParameterError(f"--from-study: best_designs.json must be <= {_MAX_STUDY_JSON} bytes")
    try:
        doc = json.loads(f.read_text(), parse_constant=_reject_constant)
    except (ValueError, UnicodeDecodeError) as exc:
        raise ParameterError(f"--from-study: best_designs.json is not valid JSON ({exc})") from None
    if not isinstance(doc, list):
        raise ParameterError("--from-study: best_designs.json must be a list of designs")
    rows = [d for d in doc if isinstance(d, dict) and d.get("family") == family
            and isinstance(d.get("params"), dict) and isinstance(d.get("limits_si"), dict)
            and isinstance(d.get("scene"), dict)]
    if limits_name is not None:
        rows = [d for d in rows if d.get("limits") == limits_name]
    if ratio is not None:
        rows = [d for d in rows if isinstance(d.get("ratio_u_over_t"), (int, float))
                and math.isclose(float(d["ratio_u_over_t"]), ratio, rel_tol=1e-9)]
    else:
        main = [d for d in rows if d.get("main_ratio") is True]
        rows = main or rows
    if not rows:
        raise ParameterError(f"--from-study: no {family} design in best_designs.json"
                             + (f" for limits {limits_name!r}" if limits_name else "")
                             + (f" at ratio {ratio:g}" if ratio is not None else ""))

    def key(d):
        v = d.get("p95_s")
        return v if isinstance(v, (int, float)) and math.isfinite(v) else math.inf

    return min(rows, key=key)


def _cmd_export_path(args) -> int:
    from .. import _validate as _v
    from ..errors import ParameterError
    from ..geometry import PegHole, ToleranceBox, Uncertainty
    from ..paths import FAMILIES, RobotLimits, Scene, design, read_waypoints_csv
    from ..paths.export import export_path, limits_from_si, safe_label
    from ..search.frequency_search import uncertainty_for_ratio

    fam = args.family
    if fam not in FAMILIES:
        raise ParameterError(f"--family must be one of {sorted(FAMILIES)} (got {fam!r})")
    trial = _v.in_range("--trial-s", args.trial_s, 0.0, 600.0, lo_open=True, unit="s")
    ph = PegHole()
    tol = ph.tolerance_box()
    source = "defaults"
    if args.from_study:
        entry = _from_study(args.from_study, fam, args.limits, args.ratio)
        sc = entry["scene"]
        try:
            unc = Uncertainty(sc["ux1_m"], sc["ux2_m"], sc["uy1_m"], sc["uy2_m"])
            tol = ToleranceBox(sc["tx_m"], sc["ty_m"])
            lim = limits_from_si(entry["limits_si"])
        except (KeyError, TypeError) as exc:
            raise ParameterError(f"--from-study: a design's scene or limits lack {exc}") from None
        if isinstance(sc.get("trial_s"), (int, float)):
            trial = _v.in_range("best_designs.json trial_s", sc["trial_s"], 0.0, 600.0,
                                lo_open=True, unit="s")
        params = dict(entry["params"])
        ratio = entry.get("ratio_u_over_t")
        source = (f"study best design (limits {safe_label(entry.get('limits'))}, "
                  f"U/T {safe_label(ratio)})")
    else:
        ratio = _DEFAULT_RATIO if args.ratio is None else _v.positive("--ratio", args.ratio)
        unc = uncertainty_for_ratio(ratio, tol)
        lim = RobotLimits.from_peg_hole(ph, stop_rule=args.stop_rule or "paper",
                                        name="default (paper bench)")
        params = _DEFAULTS[fam](min(tol.tx_m, tol.ty_m))
    if args.stop_rule and args.from_study and args.stop_rule != lim.stop_rule:
        raise ParameterError(f"--stop-rule {args.stop_rule} differs from the study's "
                             f"{lim.stop_rule!r}: the design was made for that rule")
    params.update(_params(args.param))
    if fam == "waypoints":
        if args.waypoints:
            params["points_m"] = read_waypoints_csv(args.waypoints)
        if "points_m" not in params:
            raise ParameterError("--waypoints CSV is required for --family waypoints "
                                 "(unless --from-study gives the points)")
    scene = Scene(unc, tol, lim, trial_s=trial)
    path = design(fam, params).build(scene)
    lim.check(path, t_end_s=trial)
    periodic = not math.isfinite(getattr(path, "duration_s", math.inf))
    shown = {k: (f"{len(v)} waypoints" if k == "points_m" else v) for k, v in params.items()}
    meta = {"source": source, "params": json.dumps(shown, default=str),
            "ratio_u_over_t": ratio, "trial_s": trial}
    files = export_path(path, lim, args.out, rate_hz=args.rate_hz,
                        t_end_s=trial if periodic else None, meta=meta)
    doc = json.loads(files["json"].read_text())
    out = {"family": fam, "source": source, "out": str(Path(args.out)),
           "files": ",".join(p.name for p in files.values()), "rate_hz": doc["rate_hz"],
           "n_samples": doc["n_samples"], "duration_s": doc["duration_s"],
           "stop_rule": lim.stop_rule, **doc["check"]}
    emit(out, args.json)
    return 0


def register(sub) -> None:
    """Add ``export-path`` to the ``pegvib-opt`` parser."""
    p = sub.add_parser("export-path", help="write a search path as a robot trajectory "
                       "(path.csv, path.json, URScript path.script)",
                       description="Export a search path of any family, sampled at a "
                       "controller rate and re-checked against every limit on the samples.")
    p.add_argument("--family", required=True,
                   choices=list(PATH_FAMILIES))
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a design parameter in SI (the family's constructor keyword), "
                   "e.g. pitch_m=0.003, mode=angular; repeatable")
    p.add_argument("--from-study", default=None, metavar="DIR",
                   help="start from the best design of this family in a strategies study "
                   "folder (its best_designs.json)")
    p.add_argument("--limits", default=None, help="with --from-study: the limit set's name")
    p.add_argument("--ratio", type=float, default=None,
                   help="U/T ratio (default 3.516, Example 1; with --from-study the "
                   "study's main ratio)")
    p.add_argument("--waypoints", default=None, help="CSV with columns x_mm, y_mm")
    p.add_argument("--stop-rule", choices=["paper", "capture", "capture_strict"], default=None,
                   help="stop rule of the default limits (default 'paper')")
    p.add_argument("--rate-hz", type=float, default=500.0, help="controller rate (Hz)")
    p.add_argument("--trial-s", type=float, default=30.0,
                   help="trial length (s): a periodic path is exported and checked over it")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--json", action="store_true", help="print strict JSON")
    p.set_defaults(func=_cmd_export_path)
