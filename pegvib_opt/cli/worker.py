"""CLI subcommands for results you can trust: ``search-worker`` (one more worker on
the Optuna searches of a study file) and ``verify-results`` (is a folder a complete run?).
"""

from __future__ import annotations

import sys


def optuna_searches(cfg, storage: str) -> list[dict]:
    """The Optuna searches a frequency-ratio study file asks for, as keyword arguments of
    :func:`~pegvib_opt.search.optuna_search.optimise_k_theta` (``problem`` included),
    built exactly as the study builds them, so worker and study meet in one storage."""
    import tempfile
    from pathlib import Path

    from ..schemas import load_study_config
    from ..schemas.frequency_ratio import settings

    cfg = load_study_config("frequency_ratio", cfg)  # complete, validated
    with tempfile.TemporaryDirectory() as tmp:
        # the study's own plan (problems, names, sampler and patch options), from its schema
        plan = settings(cfg, Path(tmp), False).optuna_plan()
    if plan is None:
        return []
    kw = dict(plan.options, storage=storage)
    return [{"problem": prob, "study_name": name, **kw}
            for prob, name in zip(plan.problems, plan.names, strict=True)]


def _cmd_worker(args) -> int:
    from ..config import load_toml
    from ..errors import ParameterError
    from ..search.optuna_search import optimise_k_theta

    if not args.storage:
        raise ParameterError("--storage is required: the RDB URL or .journal path the study "
                             "command uses (e.g. --storage results/frequency_ratio/optuna.journal)")
    from ..schemas import apply_overrides, packaged_config

    path = args.config if args.config is not None else packaged_config("frequency_ratio")
    cfg = apply_overrides("frequency_ratio", load_toml(path), list(args.overrides),
                          source=str(path))
    jobs = optuna_searches(cfg, args.storage)
    if not jobs:
        print("search-worker: the study file has no Optuna searches ([optuna] ratios)",
              file=sys.stderr)
        return 0
    if not args.new_study:  # never start a second search beside a different one
        from ..runs.optuna_storage import redact
        from ..search.optuna_search import definition_conflict

        for job in jobs:
            diff = definition_conflict(**job)
            if diff:
                raise ParameterError(
                    f"storage {redact(str(args.storage))!r} holds the search "
                    f"{job['study_name']!r} with a different definition: {diff}. Use the "
                    f"study file (and code) the other workers use, or --new-study to start "
                    f"a new search beside it")
    for job in jobs:
        res = optimise_k_theta(**job, progress=not args.no_progress)
        print(f"{res.study_name}: {res.n_trials} trials complete, best {res.time_s:.4g} s "
              f"at k = {res.k:.4f}, θ = {res.theta_rad:.4f} rad", flush=True)
    return 0


def _cmd_verify(args) -> int:
    from ..runs import _io

    status = 0
    for d in args.dirs:
        bad = _io.verify(d)
        if bad:
            status = 1
            print(f"{d}: INCOMPLETE")
            for line in bad:
                print(f"  {line}")
        else:
            print(f"{d}: complete")
    return status


def register(sub) -> None:
    """Add ``search-worker`` and ``verify-results`` to the ``pegvib-opt`` parser."""
    from .._args import add_set_option

    p = sub.add_parser(
        "search-worker", help="one more worker on every Optuna search of a frequency-ratio "
        "study file (start it on N processes or machines)",
        description="Run trials of every Optuna search of the study file on a shared storage "
        "until each has its n_trials COMPLETE trials; `pegvib-opt study-frequency-ratio "
        "--storage S` with the same file and storage then collects the results.")
    p.add_argument("--config", default=None,
                   help="study TOML file (default: the packaged frequency-ratio file, as the "
                        "study command uses)")
    add_set_option(p)
    p.add_argument("--storage", required=True,
                   help="shared Optuna storage: an RDB URL (postgresql://user@host/db, "
                        "sqlite:///f.db) or a path ending in .journal")
    p.add_argument("--new-study", action="store_true",
                   help="start new searches when the storage holds searches of the same name "
                        "with a different definition (default: refuse, naming the fields)")
    p.add_argument("--no-progress", action="store_true", help="hide progress bars")
    p.set_defaults(func=_cmd_worker)

    p = sub.add_parser("verify-results", help="check that study output folders are complete "
                       "runs (manifest.json present and every file matches it)",
                       description="A folder is complete when its manifest.json says complete, "
                       "is well formed (signed, when PEGVIB_OPT_MANIFEST_KEY is set) and lists "
                       "exactly the visible files present, each with its size and SHA-256; "
                       "symbolic links are never followed and nothing outside the folder is "
                       "read. Exit status 0 when every folder is complete, 1 otherwise.")
    p.add_argument("dirs", nargs="+", metavar="DIR", help="study output folder")
    p.set_defaults(func=_cmd_verify)
