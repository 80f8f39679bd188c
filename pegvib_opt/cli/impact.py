"""CLI subcommands for the impact part of pegvib_opt (registered by :mod:`pegvib_opt.cli`).

* ``impact`` — one SCARA impact (Pn, Pt, Pt', post-impact velocities, γ), ``--json``,
  ``--gradient`` adds derivatives of Pn and γ;
* ``study-impact`` — the chapter-2 study (Figs 2.9–2.26 analogues, claims table);
* ``optimise-placement`` — IPOPT configuration / chamfer / hole placement.
"""

from __future__ import annotations

import math

from ..errors import ParameterError
from ..impact.nominal import D3_NOMINAL_M
from ._common import add_study_command, emit, real, study_argv


def _robot_ranges(over: dict[str, float]) -> None:
    """The robot overrides go through the study schema's ranges (lengths <= 10 m, masses
    <= 1000 kg ...), the same as ``[robot]`` in a study file."""
    from pydantic import ValidationError

    from ..schemas._base import format_validation_error
    from ..schemas.impact import Robot

    try:
        Robot.model_validate(over)
    except ValidationError as exc:
        raise ParameterError(format_validation_error(exc, Robot, "--set")) from None


def _cmd_impact(args) -> int:
    from .. import _validate as _v
    from ..impact.scara import PARAMETER_NAMES, ScaraParameters, scara_impact_model

    over: dict[str, float] = {}
    for item in args.set or []:
        if "=" not in item:
            raise ParameterError(f"--set expects NAME=VALUE (got {item!r}); names: {', '.join(PARAMETER_NAMES)}")
        k, v = (x.strip() for x in item.split("=", 1))
        if k in over:
            raise ParameterError(f"--set {k} given twice ({over[k]:g} and {v})")
        if k not in PARAMETER_NAMES:
            raise ParameterError(f"--set {k}: unknown robot parameter; names: {', '.join(PARAMETER_NAMES)}")
        try:
            over[k] = _v.finite(f"--set {k}", float(v))
        except ValueError:
            raise ParameterError(f"--set {k} must be a number (got {v!r})") from None
    _robot_ranges(over)
    params = ScaraParameters().replace(**over)
    deg = math.pi / 180
    q = [args.theta1_deg * deg, args.theta2_deg * deg, args.d3_m, args.theta4_deg * deg]
    qd = [args.theta1_dot_rad_s, args.theta2_dot_rad_s, args.speed_m_s, args.theta4_dot_rad_s]
    kw = dict(alpha_rad=args.alpha_deg * deg, phi_rad=args.phi_deg * deg,
              e=args.e, mu=args.mu, mu_prime=args.mu_prime, dx_m=args.dx_m, dy_m=args.dy_m,
              params=params.vector())
    model = scara_impact_model()
    kw["allow_energy_gain"] = bool(args.allow_energy_gain)
    kw["impact_law"] = args.impact_law
    r = model.evaluate(q, qd, **kw)
    out = {"Pn_Ns": r.Pn_Ns, "Pt_Ns": r.Pt_Ns, "Ptp_Ns": r.Ptp_Ns, "gamma_deg": r.gamma_deg,
           "vn_pre_m_s": r.vn_pre_m_s, "vt_pre_m_s": r.vt_pre_m_s, "vn_post_m_s": r.vn_post_m_s,
           "vt_post_m_s": r.vt_post_m_s, "vtp_post_m_s": r.vtp_post_m_s,
           "theta1_dot_post_rad_s": r.qd_post[0], "theta2_dot_post_rad_s": r.qd_post[1],
           "d3_dot_post_m_s": r.qd_post[2], "theta4_dot_post_rad_s": r.qd_post[3],
           "kinetic_energy_pre_J": r.kinetic_energy_pre_J, "kinetic_energy_post_J": r.kinetic_energy_post_J,
           "energy_gain": r.energy_gain, "impact_law": r.impact_law}
    if r.impact_law == "stronge":
        out["regime"] = r.regime
    if args.gradient:
        for name, key in (("Pn", "Pn_Ns"), ("gamma", "gamma_rad")):
            g = model.gradient(name, q, qd, **kw)
            out[f"d{key}_dtheta2_per_rad"] = float(g["q"][1])
            out[f"d{key}_dtheta4_per_rad"] = float(g["q"][3])
            out[f"d{key}_dalpha_per_rad"] = float(g["alpha"][0])
            out[f"d{key}_de"] = float(g["e"][0])
            out[f"d{key}_dmu"] = float(g["mu"][0])
            for pn in ("m3_kg", "a2_m"):
                out[f"d{key}_d{pn}"] = float(g["p"][PARAMETER_NAMES.index(pn)])
    emit(out, args.json)
    return 0


def register(sub) -> None:
    """Add this area's subcommands to the pegvib-opt parser."""
    p = sub.add_parser("impact", help="one SCARA impact: normal/tangential impulses, post-impact "
                       "velocities, departure angle (Eqs 2.14-2.22)",
                       description="One impact of the SCARA of Tables 2.1-2.2 on the chamfer.")
    p.add_argument("--theta1-deg", type=real("theta1-deg", -360, 360, unit="deg"), default=0.0,
                   help="joint 1 angle (deg)")
    p.add_argument("--theta2-deg", type=real("theta2-deg", -360, 360, unit="deg"), default=90.0,
                   help="joint 2 angle (deg); 0 or 180 is singular")
    p.add_argument("--d3-m", type=real("d3-m", -10, 10, unit="m"), default=D3_NOMINAL_M,
                   help="joint 3 displacement (m)")
    p.add_argument("--theta4-deg", type=real("theta4-deg", -360, 360, unit="deg"), default=0.0,
                   help="joint 4 angle (deg)")
    for j, unit in (("theta1-dot-rad-s", "rad/s"), ("theta2-dot-rad-s", "rad/s")):
        p.add_argument(f"--{j}", type=real(j, -100, 100, unit=unit), default=0.0,
                       help=f"pre-impact joint {j[5]} speed ({unit})")
    p.add_argument("--speed-m-s", type=real("speed-m-s", -10, 10, unit="m/s"), default=0.05,
                   help="pre-impact insertion speed ḋ3 (m/s); must approach the chamfer")
    p.add_argument("--theta4-dot-rad-s", type=real("theta4-dot-rad-s", -100, 100, unit="rad/s"),
                   default=0.0, help="pre-impact joint 4 speed (rad/s)")
    p.add_argument("--alpha-deg", type=real("alpha-deg", 0, 90, lo_open=True, hi_open=True,
                                            unit="deg"),
                   default=45.0, help="chamfer angle α")
    p.add_argument("--phi-deg", type=real("phi-deg", -360, 360, unit="deg"), default=45.0,
                   help="contact location φ (deg)")
    p.add_argument("--e", type=real("coefficient of restitution", 0, 1), default=0.3,
                   help="coefficient of restitution")
    p.add_argument("--mu", type=real("mu", 0, 2), default=0.2,
                   help="friction coefficient along t")
    p.add_argument("--mu-prime", type=real("mu-prime", 0, 2), default=None,
                   help="friction along t' (default: --mu)")
    p.add_argument("--dx-m", type=real("dx-m", -1, 1, unit="m"), default=0.0,
                   help="contact offset d_x from the joint-4 axis (m)")
    p.add_argument("--dy-m", type=real("dy-m", -1, 1, unit="m"), default=0.0,
                   help="contact offset d_y (m)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a robot parameter of Table 2.2, e.g. --set m3_kg=8 (repeatable)")
    p.add_argument("--allow-energy-gain", action="store_true",
                   help="accept a result where the paper's friction law adds kinetic energy (marked "
                        "energy_gain: true); by default that is an error")
    p.add_argument("--impact-law", choices=("paper", "stronge"), default="paper",
                   help="paper: Eqs 2.11-2.14 as printed (default); stronge: Stronge's energetic "
                        "law with Coulomb stick-slip, never adds kinetic energy (needs --mu-prime "
                        "omitted or equal to --mu)")
    p.add_argument("--gradient", action="store_true", help="add derivatives of Pn and γ (under "
                   "stronge: inside the stick-slip regime reported as 'regime')")
    p.add_argument("--json", action="store_true", help="print strict JSON")
    p.set_defaults(func=_cmd_impact)

    add_study_command(sub, "study-impact", main="pegvib_opt.workflows.impact:main",
                      help="chapter-2 study (Figs 2.9-2.26 analogues, claims table)",
                      default_out="results/impact")
    add_study_command(sub, "optimise-placement", main="pegvib_opt.workflows.placement:main",
                      help="IPOPT: configuration, chamfer angle, Pareto front, min-max hole "
                           "placement (under --impact-law stronge: a derivative-free search)",
                      default_out="results/placement")
    p = sub.choices["optimise-placement"]
    p.add_argument("--impact-law", choices=("paper", "stronge"), default=None,
                   help="impact law of the study (same as --set conditions.impact_law=...): paper "
                        "(Eqs 2.11-2.14, IPOPT) or stronge (Stronge's energetic stick-slip law, "
                        "derivative-free placement search); the other law is compared beside it "
                        "unless placement.compare_laws = false")
    p.add_argument("--json", action="store_true", help="print the optima as strict JSON")

    def _run_placement(args) -> int:
        from ..workflows.placement import main

        argv = study_argv(args)
        if args.impact_law:
            argv += ["--impact-law", args.impact_law]
        if args.json:
            argv.append("--json")
        return main(argv)

    p.set_defaults(func=_run_placement)
