"""``python -m pegvib_opt.cli`` runs the console script."""

from . import main

raise SystemExit(main())
