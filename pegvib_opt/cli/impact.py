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
from ._common import add_study_command, emit


def _cmd_impact(args) -> int:
    from .. import _validate as _v
    from ..impact.scara import PARAMETER_NAMES, ScaraParameters, scara_impact_model

    over = {}
    for item in args.set or []:
        if "=" not in item:
            raise ParameterError(f"--set expects NAME=VALUE (got {item!r}); names: {', '.join(PARAMETER_NAMES)}")
        k, v = item.split("=", 1)
        try:
            over[k.strip()] = float(v)
        except ValueError:
            raise ParameterError(f"--set {k.strip()} must be a number (got {v!r})") from None
    params = ScaraParameters().replace(**over)
    deg = math.pi / 180
    q = [_v.finite("theta1-deg", args.theta1_deg) * deg, _v.finite("theta2-deg", args.theta2_deg) * deg,
         args.d3_m, _v.finite("theta4-deg", args.theta4_deg) * deg]
    qd = [args.theta1_dot_rad_s, args.theta2_dot_rad_s, args.speed_m_s, args.theta4_dot_rad_s]
    alpha = _v.in_range("alpha-deg (chamfer angle)", args.alpha_deg, 0.0, 90.0, lo_open=True, hi_open=True,
                        unit="deg")
    kw = dict(alpha_rad=alpha * deg, phi_rad=_v.finite("phi-deg", args.phi_deg) * deg,
              e=args.e, mu=args.mu, mu_prime=args.mu_prime, dx_m=args.dx_m, dy_m=args.dy_m,
              params=params.vector())
    model = scara_impact_model()
    kw["allow_energy_gain"] = bool(args.allow_energy_gain)
    r = model.evaluate(q, qd, **kw)
    out = {"Pn_Ns": r.Pn_Ns, "Pt_Ns": r.Pt_Ns, "Ptp_Ns": r.Ptp_Ns, "gamma_deg": r.gamma_deg,
           "vn_pre_m_s": r.vn_pre_m_s, "vt_pre_m_s": r.vt_pre_m_s, "vn_post_m_s": r.vn_post_m_s,
           "vt_post_m_s": r.vt_post_m_s, "vtp_post_m_s": r.vtp_post_m_s,
           "theta1_dot_post_rad_s": r.qd_post[0], "theta2_dot_post_rad_s": r.qd_post[1],
           "d3_dot_post_m_s": r.qd_post[2], "theta4_dot_post_rad_s": r.qd_post[3],
           "kinetic_energy_pre_J": r.kinetic_energy_pre_J, "kinetic_energy_post_J": r.kinetic_energy_post_J,
           "energy_gain": r.energy_gain}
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
    p.add_argument("--theta1-deg", type=float, default=0.0, help="joint 1 angle (deg)")
    p.add_argument("--theta2-deg", type=float, default=90.0, help="joint 2 angle (deg); 0 or 180 is singular")
    p.add_argument("--d3-m", type=float, default=D3_NOMINAL_M, help="joint 3 displacement (m)")
    p.add_argument("--theta4-deg", type=float, default=0.0, help="joint 4 angle (deg)")
    p.add_argument("--theta1-dot-rad-s", type=float, default=0.0, help="pre-impact joint 1 speed")
    p.add_argument("--theta2-dot-rad-s", type=float, default=0.0, help="pre-impact joint 2 speed")
    p.add_argument("--speed-m-s", type=float, default=0.05, help="pre-impact insertion speed ḋ3 (m/s)")
    p.add_argument("--theta4-dot-rad-s", type=float, default=0.0, help="pre-impact joint 4 speed")
    p.add_argument("--alpha-deg", type=float, default=45.0, help="chamfer angle α in (0, 90) deg")
    p.add_argument("--phi-deg", type=float, default=45.0, help="contact location φ (deg)")
    p.add_argument("--e", type=float, default=0.3, help="coefficient of restitution in [0, 1]")
    p.add_argument("--mu", type=float, default=0.2, help="friction coefficient along t (>= 0)")
    p.add_argument("--mu-prime", type=float, default=None, help="friction along t' (default: --mu)")
    p.add_argument("--dx-m", type=float, default=0.0, help="contact offset d_x from the joint-4 axis (m)")
    p.add_argument("--dy-m", type=float, default=0.0, help="contact offset d_y (m)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a robot parameter of Table 2.2, e.g. --set m3_kg=8 (repeatable)")
    p.add_argument("--allow-energy-gain", action="store_true",
                   help="accept a result where the paper's friction law adds kinetic energy (marked "
                        "energy_gain: true); by default that is an error")
    p.add_argument("--gradient", action="store_true", help="add derivatives of Pn and γ")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_impact)

    add_study_command(sub, "study-impact", main="pegvib_opt.workflows.impact:main",
                      help="chapter-2 study (Figs 2.9-2.26 analogues, claims table)",
                      default_config="studies/impact.toml", default_out="results/impact")
    add_study_command(sub, "optimise-placement", main="pegvib_opt.workflows.placement:main",
                      help="IPOPT: configuration, chamfer angle, Pareto front, min-max hole "
                           "placement",
                      default_config="studies/placement.toml", default_out="results/placement")
