"""Speed of the impact model, measured in one run (``make bench``; ``python studies/bench_impact.py``).

Prints evaluations per second (single thread) of
  1. the batched CasADi function (``Function.map``, serial, SX virtual machine),
  2. the same function compiled from CasADi-generated C (ImpactModel.compile, gcc -O2), batched,
  3. a per-point loop over the CasADi function, and over the validated ``evaluate``,
  4. a per-point loop over a Pinocchio-based evaluator (crba + frame Jacobian + numpy solve of
     the (n+3)x(n+3) system),
the ratios between them, the agreement of their outputs, and the time of one placement
solve (IPOPT, 24 phi samples). Targets of issue 3: >= 1e5 evals/s per core, >= 10x the
Pinocchio loop, placement < 1 s. Then Stronge's law (issue 26): the compiled per-point
kernel against the vectorised one it replaced, on the same points, and the whole
Stronge batch against the paper's.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from pegvib_opt.impact.model import ImpactModel
from pegvib_opt.impact.placement import PlacementProblem, optimise_placement
from pegvib_opt.impact.scara import ScaraParameters, scara_impact_model, scara_manipulator


def _points(N, seed=0):
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(-3, 3, N), rng.uniform(0.3, 2.8, N), np.full(N, 0.2), rng.uniform(-3, 3, N)])
    qd = np.column_stack([np.zeros(N), np.zeros(N), np.full(N, 0.05), np.zeros(N)])
    return q, qd, rng.uniform(0.2, 1.3, N), rng.uniform(0, 2 * math.pi, N), rng.uniform(0, 1, N)


def _rot(alpha, phi):
    c, s = math.cos(-phi), math.sin(-phi)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    b = math.pi - alpha
    Rx = np.array([[1, 0, 0], [0, math.cos(b), -math.sin(b)], [0, math.sin(b), math.cos(b)]])
    Ry = np.array([[0, 0, 1.0], [0, 1, 0], [-1.0, 0, 0]])
    return Rz @ Rx @ Ry


def pinocchio_impact(model, data, fid, q, qd, alpha, phi, e, mu, mup):
    """Reference evaluator from Pinocchio's M(q) and frame Jacobian (contact on the tool axis)."""
    import pinocchio as pin

    n = q.size
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    Jc = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
    R = data.oMf[fid].rotation @ _rot(alpha, phi)
    JR = Jc.T @ R
    A = np.zeros((n + 3, n + 3))
    A[:n, :n], A[:n, n:] = M, -JR
    A[n, :n] = JR[:, 0]
    A[n + 1, n], A[n + 1, n + 1], A[n + 2, n], A[n + 2, n + 2] = mu, -1, mup, -1
    vn = JR[:, 0] @ qd
    x = np.linalg.solve(A, np.concatenate([M @ qd, [-e * vn, 0, 0]]))
    v2 = R.T @ (Jc @ x[:n])
    return -x[n], math.atan2(e * vn, v2[1])


def _timeit(fn, min_time=1.0):
    n, t = 0, 0.0
    t0 = time.perf_counter()
    while t < min_time:
        fn()
        n += 1
        t = time.perf_counter() - t0
    return t / n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="points of the batched evaluation")
    ap.add_argument("--n-loop", type=int, default=2000, help="points of the per-point loops")
    ap.add_argument("--no-codegen", action="store_true", help="skip the generated-C variant")
    ap.add_argument("--n-stronge", type=int, default=20_000, help="points of the Stronge batch")
    ap.add_argument("--n-stronge-old", type=int, default=1000,
                    help="points of the old vectorised Stronge kernel (~1 ms each)")
    args = ap.parse_args(argv)

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    m = scara_impact_model()
    pv = ScaraParameters().vector()
    N = args.n
    q, qd, al, ph, e = _points(N)
    mu = 0.2
    chunk = 4096
    F = m.function.map(chunk)

    def batched(F=F):
        out = []
        for s in range(0, N - chunk + 1, chunk):
            sl = slice(s, s + chunk)
            out.append(F(q[sl].T, qd[sl].T, al[sl], ph[sl], 0, 0, e[sl], mu, mu, pv)[0])
        return out

    n_b = (N // chunk) * chunk
    t_b = _timeit(batched, 2.0) / n_b
    Pn_b = np.hstack([np.array(x).ravel() for x in batched()])

    t_c = None
    if not args.no_codegen:
        mc = ImpactModel(m.sym, params=m._sx_in[-1], param_values=m.param_values, param_names=m.param_names)
        t0 = time.perf_counter()
        ok = mc.compile()
        t_compile = time.perf_counter() - t0
        if ok:
            Fc = mc.mapped(chunk)
            t_c = _timeit(lambda: batched(Fc), 2.0) / n_b
            Pn_c = np.hstack([np.array(x).ravel() for x in batched(Fc)])
        else:
            print("generated C skipped: no working C compiler")

    L = args.n_loop
    f = m.function

    def loop_fn():
        for i in range(L):
            f(q[i], qd[i], al[i], ph[i], 0, 0, e[i], mu, mu, pv)

    t_l = _timeit(loop_fn, 1.0) / L

    def loop_eval():
        for i in range(L):
            m.evaluate(q[i], qd[i], alpha_rad=al[i], phi_rad=ph[i], e=e[i], mu=mu, params=pv,
                       allow_energy_gain=True)  # random points: the paper's law as printed

    t_e = _timeit(loop_eval, 1.0) / L
    model, fid = scara_manipulator().to_pinocchio()
    data = model.createData()

    def loop_pin():
        for i in range(L):
            pinocchio_impact(model, data, fid, q[i], qd[i], al[i], ph[i], e[i], mu, mu)

    t_p = _timeit(loop_pin, 1.0) / L
    Pn_p = np.array([pinocchio_impact(model, data, fid, q[i], qd[i], al[i], ph[i], e[i], mu, mu)[0] for i in range(L)])
    diff = float(np.abs(Pn_p - Pn_b[:L]).max() / np.abs(Pn_p).max())

    # one placement solve (build excluded), 24 phi samples
    prob = PlacementProblem()
    t0 = time.perf_counter()
    opt = optimise_placement(prob, n_starts=3, seed=0, refine=False)
    t_total = time.perf_counter() - t0
    solves = opt.starts.solve_time_s.to_numpy()

    print("impact model (SCARA, 4 joints), single thread")
    print(f"  batched CasADi map (SX VM), {n_b} points : {1 / t_b:12.0f} evals/s")
    if t_c is not None:
        print(f"  batched generated C, ImpactModel.compile() (codegen+gcc {t_compile:.1f} s): {1 / t_c:10.0f} evals/s"
              f"   (max rel diff vs SX {np.abs(Pn_c - Pn_b).max() / np.abs(Pn_b).max():.1e})")
    print(f"  per-point loop, casadi Function call       : {1 / t_l:12.0f} evals/s")
    print(f"  per-point loop, validated evaluate()       : {1 / t_e:12.0f} evals/s")
    print(f"  per-point loop, Pinocchio-based evaluator  : {1 / t_p:12.0f} evals/s"
          f"   (max rel diff of Pn vs CasADi {diff:.1e})")
    print("ratios")
    print(f"  batched SX / Pinocchio loop   : {t_p / t_b:8.1f} x   (target >= 10)")
    if t_c is not None:
        print(f"  batched C  / Pinocchio loop   : {t_p / t_c:8.1f} x")
    print(f"  batched SX / per-point casadi : {t_l / t_b:8.1f} x")
    best = min(t_b, t_c or t_b)
    print(f"  best batched evals/s          : {1 / best:12.0f}   (target >= 1e5 per core)")
    print("placement (IPOPT, min-max over 24 phi samples, 4 variables)")
    print(f"  one solve: median {np.median(solves):.3f} s, max {solves.max():.3f} s over {len(solves)} solves"
          f"   (target < 1 s); build + {len(solves)} solves {t_total:.2f} s")
    _bench_stronge(args.n_stronge, args.n_stronge_old)
    return 0


def _bench_stronge(n: int, n_old: int) -> None:
    """Stronge's law (issue 26) on SCARA contacts of the study (peg moving straight down,
    the other joints at rest, e = 0.3, mu = 0.2): the kernel alone, compiled (numba, per
    point) against the vectorised numpy kernel it replaced in the batch, on the same
    points; and the whole evaluate_batch (CasADi W, u0 and outputs in generated C plus
    the compiled kernel) against the paper's law."""
    from pegvib_opt.impact.laws import stronge_functions
    from pegvib_opt.impact.stronge import stronge_impulse

    m = scara_impact_model()
    m.compile()
    rng = np.random.default_rng(5)
    q = np.column_stack([np.zeros(n), rng.uniform(0.3, 2.8, n), np.full(n, 0.2), rng.uniform(-3, 3, n)])
    qd = np.column_stack([np.zeros(n), np.zeros(n), np.full(n, 0.05), np.zeros(n)])
    al, ph = rng.uniform(0.3, 1.3, n), rng.uniform(0, 2 * math.pi, n)
    pre = stronge_functions(m)[0].map(n)
    Wf, u = pre(q.T, qd.T, al, ph, 0.0, 0.0, 0.3, 0.2, 0.2, np.tile(m.param_values.reshape(-1, 1), (1, n)))
    W = np.array(Wf).T.reshape(n, 3, 3).transpose(0, 2, 1)
    u0 = np.array(u).T
    stronge_impulse(W[:4], u0[:4], 0.2, 0.3)  # compile / load the kernel
    t_new = _timeit(lambda: stronge_impulse(W, u0, 0.2, 0.3), 1.0) / n
    k = min(n_old, n)
    t_old = _timeit(lambda: stronge_impulse(W[:k], u0[:k], 0.2, 0.3, kernel="vectorised"), 1.0) / k
    a = stronge_impulse(W[:k], u0[:k], 0.2, 0.3)["p"]
    b = stronge_impulse(W[:k], u0[:k], 0.2, 0.3, kernel="vectorised")["p"]
    diff = float((np.abs(a - b).max(axis=1) / (u0[:k, 0] / W[:k, 0, 0])).max())
    kw = dict(alpha_rad=al, phi_rad=ph, e=0.3, mu=0.2, on_invalid="mask", allow_energy_gain=True)
    m.evaluate_batch(q[:8], qd[:8], **{**kw, "alpha_rad": al[:8], "phi_rad": ph[:8]}, impact_law="stronge")
    t_bs = _timeit(lambda: m.evaluate_batch(q, qd, **kw, impact_law="stronge"), 1.0) / n
    t_bp = _timeit(lambda: m.evaluate_batch(q, qd, **kw), 1.0) / n
    print("Stronge's law (SCARA contacts, e = 0.3, mu = 0.2), single thread")
    print(f"  kernel, compiled (numba, per point), {n} points : {1 / t_new:10.0f} impacts/s")
    print(f"  kernel, vectorised (numpy, the old batch), {k} points: {1 / t_old:8.0f} impacts/s"
          f"   (max diff {diff:.1e} of the impulse scale)")
    print(f"  evaluate_batch(impact_law='stronge')            : {1 / t_bs:10.0f} impacts/s")
    print(f"  evaluate_batch(impact_law='paper')              : {1 / t_bp:10.0f} impacts/s")
    print("ratios")
    print(f"  compiled / vectorised kernel  : {t_old / t_new:8.1f} x")
    print(f"  paper / stronge batch         : {t_bs / t_bp:8.1f} x   (the price of the consistent law)")


if __name__ == "__main__":
    raise SystemExit(main())
