"""Co-design study: ``python studies/codesign.py --config studies/codesign.toml --out results/codesign``."""

from pegvib_opt.workflows.codesign import main

if __name__ == "__main__":
    raise SystemExit(main())
