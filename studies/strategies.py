"""Search-strategy study: ``python studies/strategies.py --config FILE --out DIR``."""

from pegvib_opt.workflows.strategies import main

if __name__ == "__main__":
    raise SystemExit(main())
