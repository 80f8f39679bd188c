"""Old module paths of the issue-18 layout, kept working for one release.

``import pegvib_opt.path``, ``from pegvib_opt.search.strategy_field import ...`` and the
like still work: a finder on ``sys.meta_path`` answers for each old name in
:data:`MOVED` by importing the new module and putting that same module object in
``sys.modules`` under the old name too (one module, two names: classes keep their new
``__module__``, old pickles still load), with a :class:`DeprecationWarning`. The old
names go in the next release.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

__all__ = ["MOVED", "install"]

MOVED: dict[str, str] = {
    "pegvib_opt._io": "pegvib_opt.runs._io",
    "pegvib_opt.identity": "pegvib_opt.runs.identity",
    "pegvib_opt.parallel": "pegvib_opt.runs.parallel",
    "pegvib_opt.provenance": "pegvib_opt.runs.provenance",
    "pegvib_opt.report": "pegvib_opt.runs.report",
    "pegvib_opt.search.optuna_storage": "pegvib_opt.runs.optuna_storage",
    "pegvib_opt.search.optuna_background": "pegvib_opt.search.optuna_search",  # k-θ part; runner in runs
    "pegvib_opt.search.strategies": "pegvib_opt.strategies.evaluate",
    "pegvib_opt.search.strategy_bench": "pegvib_opt.strategies.bench",
    "pegvib_opt.search.strategy_bound": "pegvib_opt.strategies.bound",
    "pegvib_opt.search.strategy_claims": "pegvib_opt.strategies.claims",
    "pegvib_opt.search.strategy_field": "pegvib_opt.strategies.field",
    "pegvib_opt.search.strategy_offsets": "pegvib_opt.strategies.offsets",
    "pegvib_opt.search.strategy_plots": "pegvib_opt.strategies.plots",
    "pegvib_opt.search.strategy_rows": "pegvib_opt.strategies.rows",
    "pegvib_opt.workflows._strategies_bench": "pegvib_opt.strategies.bench_section",
    "pegvib_opt.workflows._strategies_figures": "pegvib_opt.strategies.figure_section",
    "pegvib_opt.workflows._strategies_tables": "pegvib_opt.strategies.tables",
    "pegvib_opt.workflows._strategies_config": "pegvib_opt.schemas.strategies",
    "pegvib_opt.path": "pegvib_opt.paths.trajectories",
    # what a study file means: one place per study, its schema module
    "pegvib_opt.workflows._frequency_ratio_config": "pegvib_opt.schemas.frequency_ratio",
    "pegvib_opt.workflows._engagement_setup": "pegvib_opt.schemas.engagement",
    "pegvib_opt.workflows._codesign_bench": "pegvib_opt.codesign.bench",
}
"""Old module name -> its new home."""


def _warn(old: str, new: str, stacklevel: int) -> None:
    warnings.warn(f"{old} moved to {new}; the old name goes in the next release",
                  DeprecationWarning, stacklevel=stacklevel)


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        return None  # a throw-away module; exec_module replaces it in sys.modules

    def exec_module(self, module) -> None:
        old = module.__name__
        new = MOVED[old]
        _warn(old, new, stacklevel=2)
        # the import system returns whatever sys.modules holds under the name afterwards
        sys.modules[old] = importlib.import_module(new)


_FINDER = _Alias()


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Alias) for f in sys.meta_path):
        sys.meta_path.insert(0, _FINDER)


def old_attribute(package: str, name: str):
    """The module an old name ``<package>.<name>`` stands for, imported (for a
    package's ``__getattr__``), or ``None`` if it is not an old name."""
    full = f"{package}.{name}"
    if full not in MOVED:
        return None
    return importlib.import_module(full)
