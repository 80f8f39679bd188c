"""Chapter-3 frequency-ratio study: ``python studies/frequency_ratio.py --config FILE --out DIR``."""

from pegvib_opt.workflows.frequency_ratio import main

if __name__ == "__main__":
    raise SystemExit(main())
