"""Chapter-2 impact study: ``python studies/impact.py --config studies/impact.toml --out results/impact``."""

from pegvib_opt.workflows.impact import main

if __name__ == "__main__":
    raise SystemExit(main())
