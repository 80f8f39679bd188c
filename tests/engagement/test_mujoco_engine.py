"""The MuJoCo bench (issue 19.4) against the quasi-static bench: reduced scenarios in
the default suite, a fuller comparison marked slow.

The tolerances below are the agreement the two engines reach on each scenario
(measured: press test within ~7 %, first contact heights within 2 µm, approach
forces within ~15 %); they are checks that the MuJoCo scene is the same bench (same
geometry, compliance, sensor, rules), not a claim that the engines agree
everywhere — ``engines.csv`` reports every difference, whatever it is.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from pegvib_opt.engagement.bench import BenchParams, SimulatedBench  # noqa: E402
from pegvib_opt.engagement.contact import relative_compliance  # noqa: E402
from pegvib_opt.engagement.experiments import eight_points  # noqa: E402
from pegvib_opt.engagement.mujoco_engine import MujocoBench, make_bench  # noqa: E402
from pegvib_opt.engagement.mujoco_scene import MujocoOptions  # noqa: E402
from pegvib_opt.engagement.strategy import ForceStrategy, StrategyParams  # noqa: E402
from pegvib_opt.errors import ParameterError  # noqa: E402
from pegvib_opt.paths.trajectories import LissajousPath  # noqa: E402

QUIET = BenchParams(force_noise_n=0.0, moment_noise_nm=0.0)


@pytest.fixture(scope="module")
def engines():
    return SimulatedBench(QUIET), MujocoBench(QUIET)


def test_mount_tendons_sum_to_the_relative_stiffness(engines):
    """The six tendon springs of the scene add up to K = C_rel⁻¹ (the same compliance
    matrix as the quasi-static bench): K reassembled from the compiled model."""
    mb = engines[1]
    m = mb.model
    k = np.zeros((6, 6))
    for t in range(m.ntendon):
        a = np.zeros(6)
        for j in range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t]):
            a[m.wrap_objid[j] - 3] = m.wrap_prm[j]  # joints 3..8 are the mount's
        k += m.tendon_stiffness[t] * np.outer(a, a) if np.ndim(m.tendon_stiffness[t]) == 0 \
            else m.tendon_stiffness[t][0] * np.outer(a, a)
    kk = np.linalg.inv(relative_compliance(QUIET))
    assert np.allclose(k, kk, rtol=1e-9, atol=1e-9 * np.abs(kk).max())


def test_contact_height_matches_the_analytic_surface(engines):
    """First-contact heights: on the flat top within 3 µm; on the chamfer the MuJoCo
    piece is the inscribed 128-facet pyramid (≤ 4.5 µm low), its rim a 96-gon of
    20 µm capsules (≤ 6.8 µm sagitta, the rounded edge meets a 45° face 8 µm late),
    so within 25 µm there, and always lower (never a phantom contact)."""
    ours, mj = engines
    for off, tol in (((-30e-3, 0.0), 3e-6), ((4e-3, 4e-3), 3e-6), ((1.0e-3, 0.0), 25e-6),
                     ((0.0, -1.5e-3), 25e-6)):
        a, b = ours.contact_height(off), mj.contact_height(off)
        assert abs(a - b) < tol and b <= a + 3e-6, (off, a, b)
    # over the bore the peg passes the entry height without touching
    assert mj.contact_height((0.0, 0.0)) == -math.inf


def test_press_test_agrees(engines):
    """Static press on the flat surface: f_z of both engines within 5 % (measured
    +1.7 % at 0.1 mm; at MuJoCo steps of 0.25 ms or more the press does not settle to
    the static equilibrium, see :class:`~pegvib_opt.engagement.mujoco_scene.MujocoOptions`)."""
    ours, mj = engines
    d = np.array([0.1e-3, 0.2e-3])
    fo = ours.press_test((-30e-3, 0.0), d)
    fm = mj.press_test((-30e-3, 0.0), d)
    assert np.all(fo > 30) and np.all(np.abs(fm - fo) / fo < 0.05), (fo, fm)
    # at rest MuJoCo's force/torque sensor between mount and peg reads the contact
    # wrench the controller is given (the sensor also carries the peg's inertial
    # forces, which is why the controller reads the contact wrench)
    w, ws = mj.wrench(), mj.sensor_wrench()
    assert w[2] > 50 and np.allclose(ws, w, rtol=1e-3, atol=1e-3 * w[2]), (w, ws)


def test_approach_onto_the_chamfer_pushes_the_peg_to_the_axis(engines):
    """Slow approach at x = +1 mm, 0.2 mm below first contact: the cone pushes the
    peg towards −x with the same lateral force in both engines (within 10 %). The
    vertical force needs friction during the vertical move (the peg slides down the
    cone): MuJoCo and the converged contact model have it, the sampled model does not
    (f_z = |f_x| there), so f_z is checked against the converged model (within 20 %:
    MuJoCo's soft friction sticks part of the way, f_z/|f_x| 1.3 against 1.5)."""
    ours, mj = engines
    conv = SimulatedBench(QUIET.replace(contact_model="converged"))
    e = np.array([[1.0e-3, 0.0]])
    wo = ours.static_wrench(e, np.array([ours.contact_height((1e-3, 0.0)) - 0.2e-3]))[0]
    wc = conv.static_wrench(e, np.array([conv.contact_height((1e-3, 0.0)) - 0.2e-3]))[0]
    wm = mj.static_wrench(e, np.array([mj.contact_height((1e-3, 0.0)) - 0.2e-3]),
                          speed_m_s=5e-3)[0]
    assert wo[0] < 0 and wm[0] < 0 and wc[0] < 0
    assert abs(wm[0] - wo[0]) / abs(wo[0]) < 0.10, (wo, wm)
    assert abs(wm[2] - wc[2]) / wc[2] < 0.20, (wc, wm)
    assert wo[2] < wm[2] < wc[2] * 1.05


def test_trial_runs_the_same_controller_and_reports_the_same_fields():
    """One trial from point 5 on both engines: same protocol, result fields, event
    kinds; the MuJoCo engine engages there as the quasi-static one does."""
    a = 3.999e-3
    path = LissajousPath(a, a, 3.98, 1.1, 0.0)
    sp = StrategyParams(f_zs_n=42.0, c33_m_per_n=1 / 4.2e5)
    pt = tuple(eight_points(a, a)[4])
    res = {}
    for name in ("ours", "mujoco"):
        b = make_bench(BenchParams(), name)
        res[name] = b.run_trial(ForceStrategy(sp), path, pt, rng=np.random.default_rng(3),
                                t_max_s=10.0)
    assert res["ours"].summary().keys() == res["mujoco"].summary().keys()
    assert res["mujoco"].outcome == res["ours"].outcome == "engaged"
    assert math.isnan(res["mujoco"].friction_work_j)
    assert res["mujoco"].samples.shape[1] == 7 and len(res["mujoco"].samples) > 5
    # sensor at the paper's 25 Hz
    assert np.allclose(np.diff(res["mujoco"].samples[:, 0]), 0.04)


def test_bad_inputs():
    with pytest.raises(ParameterError, match="engine must be one of"):
        make_bench(BenchParams(), "bullet")
    with pytest.raises(ParameterError, match="timestep_s"):
        MujocoOptions(timestep_s=0.0)
    with pytest.raises(ParameterError, match="n_sectors"):
        MujocoOptions(n_sectors=4)


@pytest.mark.slow
def test_engine_comparison_table():
    """The fuller comparison: every row finite where both engines give a number; the
    Monte Carlo rows on the same seeds."""
    from pegvib_opt.engagement.engines import COLUMNS, engine_comparison
    from pegvib_opt.workflows.engagement import build_setup

    s = build_setup({})
    sp = s.strategy.replace(f_zs_n=42.0, c33_m_per_n=1 / 4.2e5)
    u = s.uncertainty
    tab = engine_comparison(s.bench_params, s.path, sp, uncertainty_half_m=(u.ux2_m, u.uy2_m),
                            seed=1, n_trials=10, sweep_duration_s=3.0,
                            sweep_amplitudes_mm=(4.0,))
    assert tuple(tab.columns) == COLUMNS
    press = tab[tab["scenario"] == "press test"].set_index("quantity")
    assert abs(press.loc["stiffness_N_per_0p1mm", "rel_diff"]) < 0.10
    mc = tab[tab["scenario"].str.startswith("monte carlo")].set_index("quantity")
    assert 0.0 <= mc.loc["success_rate", "mujoco"] <= 1.0


def test_engines_figure_cuts_no_text():
    # the study's engines.png: every label and the title inside the figure, on a table of
    # the study's shape (long scenario names, one bar far beyond ±10 %)
    import pandas as pd

    from pegvib_opt._figures import clipped_texts, new_figure
    from pegvib_opt.workflows._engagement_engines import plot_engines

    rows = [{"scenario": f"monte carlo (200 trials, step9_return = stop_height) {i}",
             "quantity": "search_time_p95_s", "unit": "s", "ours": 1.0, "mujoco": 1.0 + d,
             "rel_diff": d} for i, d in enumerate((-0.6, 0.02, 3.1))]
    fig, ax = new_figure(width="two", aspect=0.9)
    plot_engines(pd.DataFrame(rows), ax=ax, title="The bench on MuJoCo against the quasi-static "
                 "bench\n(same scenarios and seeds; 200 Monte Carlo trials)")
    assert clipped_texts(fig) == []
    # and the check can fail: the same title on one line is cut
    fig2, ax2 = new_figure(width="two", aspect=0.9)
    plot_engines(pd.DataFrame(rows), ax=ax2, title="The bench on MuJoCo against the quasi-static "
                 "bench (same scenarios and seeds; 200 Monte Carlo trials)")
    assert clipped_texts(fig2)
