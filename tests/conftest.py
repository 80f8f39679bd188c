import os

import matplotlib

matplotlib.use("Agg")
# every figure a test draws through _figures.save_figure is checked for text cut at an edge
os.environ.setdefault("PEGVIB_OPT_CHECK_FIGURES", "1")

from hypothesis import settings  # noqa: E402

settings.register_profile("ci", max_examples=50, deadline=None, derandomize=True, print_blob=True)
settings.register_profile("dev", max_examples=25, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")
