"""CLI subcommands for the force-based engagement (chapter 4), registered by
:mod:`pegvib_opt.cli`. Options are in mm, N and degrees, as in the paper; the
library works in SI.
"""

from __future__ import annotations

import math

from ..engagement.budget import MAX_SAMPLES_PER_TRIAL, trial_samples
from ._common import add_study_command, emit, real, refuse_budget, seed

_NOT_REACHED = {
    "search_time_s": "the strategy did not reach the hole before the trial ended",
    "engagement_time_s": "the peg did not engage before the trial ended",
    "first_contact_fz_n": "no contact with the surface before the trial ended",
    "final_offset_mm": "the peg did not engage, so there is no final offset",
    "circle_rule_engaged": "no Step-10 commit, so the old circle rule was not applied",
    "fz_after_lift_n": "no Step-4 move-up happened before the trial ended",
}


def _cmd_engage(args) -> int:
    refuse_budget("sensor samples of the trial", trial_samples(args.t_max_s, args.sample_rate_hz),
                  MAX_SAMPLES_PER_TRIAL, "reduce --sample-rate-hz or --t-max-s")
    if getattr(args, "own_process", False) and args.engine == "ours":
        # one short trial: plain-Python kernels unless it runs long (pegvib_opt._jit)
        from .._jit import run_short

        out, events = run_short(lambda: _engage(args))
    else:
        out, events = _engage(args)
    if args.events and args.json:  # strict JSON: the events as a list of {t_s, event}
        out["events"] = [{"t_s": round(float(t), 6), "event": note} for t, note in events]
    emit(out, args.json, _NOT_REACHED)
    if args.events and not args.json:  # one JSON line per event after the summary
        import json

        print("events:")
        for t, note in events:
            print(json.dumps({"t_s": round(float(t), 6), "event": note}, ensure_ascii=False))
    return 0


def _engage(args) -> tuple[dict, list]:
    """The trial of ``engage``: (summary with omega, events); no output."""
    import numpy as np

    from ..engagement.bench import BenchParams
    from ..engagement.strategy import ForceStrategy, StrategyParams
    from ..geometry import PegHole, Uncertainty
    from ..paths.trajectories import LissajousPath
    from ..search.vibration import amplitudes, frequency_limits

    ph = PegHole()
    tol = ph.tolerance_box()
    amp = amplitudes(Uncertainty.symmetric_mm(args.uncertainty_side_mm / 2.0), tol)
    if args.omega_rad_s is None:
        omega = frequency_limits(a_m=amp.a_m, b_m=amp.b_m, k=args.k, delay_s=args.delay_s,
                                 insertion_speed_m_s=0.05,
                                 chamfer=ph.chamfer).omega_rad_s
    else:
        omega = args.omega_rad_s
    path = LissajousPath(amp.a_m, amp.b_m, omega, args.k, math.radians(args.theta_deg))
    from ..engagement.mujoco_engine import make_bench

    bench = make_bench(BenchParams(
        friction_coefficient=args.mu, stop_delay_s=args.delay_s,
        sample_rate_hz=args.sample_rate_hz, force_noise_n=args.noise_n,
        dt_max_s=args.max_step_ms * 1e-3, stop_rule=args.stop_rule,
        contact_model=args.contact_model), args.engine)
    sp = StrategyParams(h_t_m=args.h_t_mm * 1e-3, f_zs_n=args.f_zs_n,
                        safety_factor=args.safety_factor, zero_force_n=args.zero_force_n,
                        step9_return=args.step9_return,
                        move_up=not args.no_move_up, verify_h2=not args.no_h2_check)
    res = bench.run_trial(ForceStrategy(sp), path, (args.x_mm * 1e-3, args.y_mm * 1e-3),
                          rng=np.random.default_rng(args.seed), t_max_s=args.t_max_s)
    return {"omega_rad_s": omega, "engine": args.engine, **res.summary()}, list(res.events)


def register(sub) -> None:
    """Add this area's subcommands to the pegvib-opt parser."""
    p = sub.add_parser("engage", help="one simulated engagement trial (Fig 4.4 strategy on "
                       "the simulated bench)",
                       description="One simulated engagement trial. A trial of more than "
                       f"{MAX_SAMPLES_PER_TRIAL} sensor samples ((t_max + 30 s) × sample "
                       "rate) is refused up front.")
    p.add_argument("--x-mm", type=real("x-mm", -100, 100, unit="mm"), default=4.0,
                   help="position error x of the peg from the sweep centre (mm)")
    p.add_argument("--y-mm", type=real("y-mm", -100, 100, unit="mm"), default=4.0,
                   help="position error y (mm)")
    p.add_argument("--uncertainty-side-mm", type=real("uncertainty-side-mm", 1e-6, 100, unit="mm"), default=11.18,
                   help="side of the uncertainty square (mm), sets A = B by Eq 3.3")
    p.add_argument("--k", type=real("k", 1e-3, 10), default=1.1,
                   help="frequency ratio k")
    p.add_argument("--theta-deg", type=real("theta-deg", -360, 360, unit="deg"), default=0.0,
                   help="phase θ (deg)")
    p.add_argument("--omega-rad-s", type=real("omega-rad-s", 1e-6, 1000,
                                              unit="rad/s"), default=None,
                   help="x frequency (rad/s); default from Eq 3.11")
    p.add_argument("--delay-s", type=real("delay-s", 1e-6, 10, unit="s"),
                   default=0.19, help="table stop delay t_d (s)")
    p.add_argument("--sample-rate-hz", type=real("sample-rate-hz", 1, 1000,
                                                 unit="Hz"), default=25.0,
                   help="sensor sample rate (Hz)")
    p.add_argument("--noise-n", type=real("noise-n", 0, 100, unit="N"), default=1.0,
                   help="sensor force noise (N, 1σ)")
    p.add_argument("--mu", type=real("mu", 0, 2), default=0.2,
                   help="friction coefficient")
    p.add_argument("--h-t-mm", type=real("h-t-mm", 1e-6, 10, unit="mm"), default=0.3,
                   help="Step-1 depth h_t (mm, < 0.67)")
    p.add_argument("--f-zs-n", type=real("f-zs-n", 1e-6, 10_000, unit="N"),
                   default=42.0, help="safe value F_z,s (N)")
    p.add_argument("--safety-factor", type=real("safety-factor", 0, 1), default=0.2,
                   help="s of Eq 4.3")
    p.add_argument("--zero-force-n", type=real("zero-force-n", 1e-6, 1000, unit="N"),
                   default=5.0, help="'force equal to zero' threshold (N)")
    p.add_argument("--step9-return", choices=("stop_height", "literal"), default="stop_height",
                   help="reading of Step 9's 'going back to Step 3': from the stop height "
                   "(default) or from the height after the h2 move-down (literal)")
    p.add_argument("--max-step-ms", type=real("max-step-ms", 1e-3, 20, unit="ms"),
                   default=20.0, help="physics step cap (ms, <= 20)")
    p.add_argument("--stop-rule", choices=("both", "paper", "force_limit"), default="both",
                   help="robot protection: the paper's 280 N for 5 s, an instant stop at "
                   "500 N, or both (default)")
    p.add_argument("--contact-model", choices=("sampled", "converged"), default="sampled",
                   help="contact model: sampled rim points (fast, default) or the converged "
                   "model (analytic contact points, stick-slip friction, event-bisected "
                   "steps)")
    p.add_argument("--engine", choices=("ours", "mujoco"), default="ours",
                   help="physics engine of the bench: ours (quasi-static, default) or "
                   "mujoco (the same bench and controller on MuJoCo, issue 19; "
                   "--contact-model and --max-step-ms apply to ours only)")
    p.add_argument("--no-move-up", action="store_true", help="ablation: skip Step 4")
    p.add_argument("--no-h2-check", action="store_true", help="ablation: skip Steps 8-9")
    p.add_argument("--t-max-s", type=real("t-max-s", 1e-3, 600, unit="s"),
                   default=60.0, help="timeout on the table clock (s)")
    p.add_argument("--seed", type=seed("seed"), default=0,
                   help="sensor-noise seed (an integer)")
    p.add_argument("--events", action="store_true", help="include the event log: one JSON "
                   "line {t_s, event} per event (with --json, a list under \"events\")")
    p.add_argument("--json", action="store_true", help="print strict JSON")
    p.set_defaults(func=_cmd_engage)

    add_study_command(sub, "study-engagement",
                      help="chapter-4 study on the simulated bench (8 points, contact force, "
                      "ablations, Monte Carlo, reproduction table)",
                      main="pegvib_opt.workflows.engagement:main",
                      default_out="results/engagement")
