"""How much kinetic energy the paper's friction law adds (numbers for the README).

    python studies/energy_gain.py [--n 20000] [--out results/energy_gain]

Surveys random SCARA impacts (θ4, φ, e in [0, 1], α in [5°, 85°], peg moving down at
50 mm/s, contact on the joint-4 axis) at μ = μ' = 0.2 and 0.5: at the nominal arm
(θ2 = 90°), over |θ2| in [10°, 170°] (the claims table's range) and [5°, 175°], with
the other joints at rest and moving (θ̇1, θ̇2 in ±0.5 rad/s, θ̇4 in ±2 rad/s). Writes
``energy_gain.csv``: share of valid impacts that gain energy and the largest relative
gain found (random samples, then a local search: a lower bound of the supremum).
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

from pegvib_opt._tables import write_csv
from pegvib_opt.impact.energy import energy_gain_survey


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="random configurations per case")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="results/energy_gain")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows = [energy_gain_survey(mu=mu, theta2_deg=t2, joints_moving=moving, n_samples=args.n,
                               seed=args.seed).to_dict()
            for mu in (0.2, 0.5) for t2 in ((90.0, 90.0), (10.0, 170.0), (5.0, 175.0))
            for moving in (False, True)]
    df = pd.DataFrame(rows)
    write_csv(df, args.out, "energy_gain", markdown=True)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(df[["mu", "theta2_min_deg", "theta2_max_deg", "joints_moving", "n_valid", "share_with_gain", "sampled_max_relative_gain",
                  "max_relative_gain"]].to_string(index=False))
    print(f"wrote {args.out} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
