"""Chapter-2 optimisation: ``python studies/placement.py --config studies/placement.toml --out results/placement``."""

from pegvib_opt.workflows.placement import main

if __name__ == "__main__":
    raise SystemExit(main())
