"""The converged contact model (issue 19, pegvib_opt.engagement.contact_step): friction
only dissipates, stick then slip at mu f_n, results independent of the rim sampling
and of the physics step, non-convergence reported."""


import numpy as np
import pytest

from pegvib_opt.engagement.bench import BenchParams, SimulatedBench, Surface
from pegvib_opt.engagement.experiments import eight_points
from pegvib_opt.engagement.protocol import Command, Event
from pegvib_opt.engagement.strategy import ForceStrategy
from pegvib_opt.paths.trajectories import LissajousPath

A = 3.999e-3
PATH = LissajousPath(A, A, 3.984, 1.1, 0.0)
FAR = (-(4e-3 + 30e-3), 0.0)


class Scripted:
    def __init__(self, script):
        self.script = list(script)

    def on_sample(self, obs):
        if self.script and self.script[0][0](obs):
            return self.script.pop(0)[1]
        return None


def _work_bound(p: BenchParams) -> float:
    """Largest friction work one step may show from the solve's tolerance alone:
    mu x force limit x tolerance (m of slip)."""
    return p.friction_coefficient * p.force_limit_n * p.contact_tol_m


def _random_trials(n, seed, t_max_s):
    p = BenchParams(contact_model="converged")
    b = SimulatedBench(p)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        off = tuple(rng.uniform(-5.59e-3, 5.59e-3, 2))
        out.append(b.run_trial(ForceStrategy(), PATH, off, rng=rng, t_max_s=t_max_s,
                               keep_trace=False))
    return p, out


@pytest.mark.parametrize("n", [pytest.param(4, id="4"),
                               pytest.param(1000, id="1000", marks=pytest.mark.slow)])
def test_friction_work_is_never_positive_on_random_trials(n):
    """Work of friction Σ λ_t · s over every physics step (s the slip of the contact's
    material point over the step): ≤ 0 up to the solve's tolerance, on random trials."""
    p, res = _random_trials(n, 5, 3.0 if n < 100 else 10.0)
    bound = _work_bound(p)
    worst = max(r.max_step_friction_work_j for r in res)
    assert worst <= bound, worst
    assert all(r.friction_work_j <= bound for r in res)
    assert any(r.friction_work_j < -1e-3 for r in res)  # the trials did slide


def test_friction_work_is_never_positive_on_1000_random_short_trials():
    """The same check on 1,000 random short trials of the physics step alone (the fast
    twin of the 1,000-trial test above): each presses the peg to a random depth at a
    random offset (plate, lip, chamfer, over the bore) and drags it along a random walk
    of table moves of up to 0.4 mm per step while the robot moves in z; the work of
    friction of every accepted substep is <= 0 up to the solve's tolerance."""
    from pegvib_opt.engagement import contact_step as cstep

    p = BenchParams(contact_model="converged")
    b = SimulatedBench(p)
    rng = np.random.default_rng(11)
    bound = _work_bound(p)
    n_steps, worst, slid, touched = 6, -np.inf, 0, 0
    for _ in range(1000):
        r = rng.uniform(0.0, 8.0e-3)
        ang = rng.uniform(0.0, 2.0 * np.pi)
        e0 = np.array([r * np.cos(ang), r * np.sin(ang)])
        top = b.contact_height(tuple(e0))
        top = 0.0 if not np.isfinite(top) else top
        depth = rng.uniform(0.0, 0.4e-3)
        heading = rng.uniform(0.0, 2.0 * np.pi) + np.cumsum(rng.normal(0.0, 0.6, n_steps))
        step = rng.uniform(0.0, 0.4e-3, n_steps)
        e = np.vstack([e0, e0, e0 + np.cumsum(np.column_stack([step * np.cos(heading),
                                                                step * np.sin(heading)]), 0)])
        z = np.concatenate([[top + 0.05e-3, top - depth],
                            top - depth + np.cumsum(rng.normal(0.0, 0.03e-3, n_steps))])
        summ = cstep.run_steps(b._geo, b._cfg, b._crel, b._c, np.ascontiguousarray(e[:, 0]),
                               np.ascontiguousarray(e[:, 1]), z, np.zeros(6),
                               np.zeros((b._nslot, 3)), False, 0.0)[4]  # starts clear
        worst = max(worst, summ[7])
        slid += summ[6] < -1e-4
        touched += summ[1] > 1.0
    assert worst <= bound, worst
    assert slid > 200 and touched > 500  # the trials did press and slide


def test_stick_then_slip_at_mu_fn():
    """Pressed on the flat plate, the table moved sideways in small steps: the peg
    first sticks (tangential force grows linearly with the table travel through the
    mount's compliance), then slips with |f_t| = mu f_n opposite the motion."""
    p = BenchParams(contact_model="converged", force_noise_n=0.0, moment_noise_nm=0.0,
                    surface=Surface(slope_y=0.0, waviness_amplitude_m=0.0),
                    peg_tilt_rad=(0.0, 0.0))
    b = SimulatedBench(p)
    z0 = b.contact_height(FAR) - 0.2e-3
    travel = np.linspace(0.0, 1.0e-3, 101)
    e = np.column_stack([FAR[0] + travel, np.zeros_like(travel)])
    e = np.vstack([e[:1], e])
    z = np.full(len(e), z0)
    w, _, _, summ = b._sequence(e, z, e[0], z0 + 0.3e-3)
    w = w[1:]
    ft, fn = -w[:, 0], w[:, 2]  # the table moves the peg towards +x: friction along -x
    assert summ[8] == 0  # every step converged
    mu = p.friction_coefficient
    slip = ft >= mu * fn * (1 - 1e-6)
    assert not slip[:5].any() and slip[-20:].all()
    first = int(np.argmax(slip))
    # stick: linear in the travel (constant increments)
    inc = np.diff(ft[:first])
    np.testing.assert_allclose(inc[1:], inc[1], rtol=1e-3)
    # slip: at the cone's edge and along -x
    np.testing.assert_allclose(ft[first:], mu * fn[first:], rtol=1e-6)
    assert np.all(np.abs(w[first:, 1]) < 1e-6 * fn[first:])


def test_results_do_not_depend_on_the_rim_sampling():
    """The rim points only bracket the gap minima, which are located to 1e-6 rad: 16
    and 32 coarse points give the same trials."""
    pts = eight_points(A, A)[[0, 4, 6]]
    res = {}
    for n in (16, 32):
        b = SimulatedBench(BenchParams(contact_model="converged", n_rim_brackets=n))
        res[n] = [b.run_trial(ForceStrategy(), PATH, tuple(pt), rng=np.random.default_rng(i),
                              t_max_s=8.0, keep_trace=False) for i, pt in enumerate(pts)]
    for r16, r32 in zip(res[16], res[32], strict=True):
        assert r16.outcome == r32.outcome
        assert r16.search_time_s == pytest.approx(r32.search_time_s, abs=1e-9)
        assert r16.peak_force_n == pytest.approx(r32.peak_force_n, abs=0.05)


class _Line:
    """The table moving at 20 mm/s along +x (any object with position/velocity)."""

    def position(self, t):
        t = np.asarray(t, float)
        return 20e-3 * t, 0.0 * t

    def velocity(self, t):
        t = np.asarray(t, float)
        return 20e-3 + 0.0 * t, 0.0 * t


def test_a_move_over_the_lip_does_not_depend_on_the_physics_step():
    """The peg pressed 0.25 mm into the plate 6 mm from the hole is carried by the
    table straight over the chamfer mouth (the lip crossing, rim and face leaving the
    plate): the sensed forces agree at 20, 10 and 2.5 ms steps."""
    off = (6.0e-3, 0.0)
    f = {}
    for dt in (20e-3, 10e-3, 2.5e-3):
        b = SimulatedBench(BenchParams(contact_model="converged", dt_max_s=dt,
                                       force_noise_n=0.0, moment_noise_nm=0.0))
        z0 = b.contact_height(off) - 0.25e-3
        ctl = Scripted([(lambda o: True, Command(z_target_m=z0)),
                        (lambda o: o.z_done, Command(table="start"))])
        r = b.run_trial(ctl, _Line(), off, start_height_m=z0 + 0.3e-3, t_max_s=0.35)
        f[dt] = r.samples[:, 1:4]
    n = min(len(v) for v in f.values())
    np.testing.assert_allclose(f[20e-3][:n], f[2.5e-3][:n], atol=0.5)
    np.testing.assert_allclose(f[10e-3][:n], f[2.5e-3][:n], atol=0.5)
    fz = f[2.5e-3][:n, 2]
    assert fz.max() > 80.0 and fz[-1] == 0.0  # pressed on the plate, then over the mouth


def test_non_convergence_is_an_event_in_the_trial_log():
    b = SimulatedBench(BenchParams(contact_model="converged", contact_tol_m=1e-18))
    r = b.run_trial(ForceStrategy(), PATH, (A, A), rng=np.random.default_rng(0),
                    t_max_s=1.0)
    assert r.n_unconverged_steps > 0
    ev = [e for e in r.event_log if Event.CONTACT_UNCONVERGED in e.events]
    assert ev and "not converged" in ev[0].note
