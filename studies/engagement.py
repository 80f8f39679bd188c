"""Chapter-4 engagement study: ``python studies/engagement.py --config FILE --out DIR``."""

from pegvib_opt.workflows.engagement import main

if __name__ == "__main__":
    raise SystemExit(main())
