"""What the HTML report (:mod:`pegvib_opt.runs.report`) knows and holds: the known
studies (:data:`STUDIES`, each a :class:`StudyInfo`), the order of verdicts, and the
report's content (:class:`StudyReport` per study folder, :class:`Report` for all)."""

from __future__ import annotations

import shlex
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..claims import VERDICTS

__all__ = ["STUDIES", "VERDICT_ORDER", "StudyInfo", "StudyReport", "Report", "CONFIG"]

CONFIG = "effective_config.toml"


@dataclass(frozen=True)
class StudyInfo:
    """What the report shows of one study: its usual folder name under ``results/``, a
    title, its ``pegvib-opt`` command (also its make target), its claims table and its
    key figures (stems)."""

    folder: str
    title: str
    make_target: str
    table: str
    key_figures: tuple[str, ...]

    @property
    def command(self) -> str:
        """The ``pegvib-opt`` subcommand that runs the study."""
        return self.make_target


STUDIES: tuple[StudyInfo, ...] = (
    StudyInfo("frequency_ratio", "Chapter 3 — frequency ratio k and phase θ",
              "study-frequency-ratio", "reproduction.csv",
              ("fig3_10", "fig3_12", "robust_k", "engagement_time_cdf")),
    StudyInfo("impact", "Chapter 2 — normal impulse and departure angle",
              "study-impact", "claims.csv", ("fig2_09_Pn", "fig2_10_gamma")),
    StudyInfo("placement", "Chapter 2 — configuration, chamfer and placement optimisation",
              "optimise-placement", "", ("pareto_front", "placement_map_on_axis_Pn")),
    StudyInfo("engagement", "Chapter 4 — force-based engagement on the simulated bench",
              "study-engagement", "reproduction.csv",
              ("points", "ablation", "monte_carlo_search_time")),
    StudyInfo("strategies", "Search strategies (Lissajous, spiral, raster, user path)",
              "study-strategies", "reproduction.csv",
              ("cdf_capture_bench", "best_paths_capture_bench", "p95_vs_ratio_capture_bench",
               "bench_vs_field_capture_bench")),
    StudyInfo("codesign", "Co-design of chamfer, vibration and placement",
              "study-codesign", "claims.csv", ("front_2d", "front_pairwise")),
)

#: verdicts by meaning: agreement first, then partial, disagreement, undecided, and the
#: rows that confirm nothing (inputs, modelling choices, calibrations, references)
VERDICT_ORDER: tuple[str, ...] = ("reproduced", "holds", "close", "partly", "differs",
                                  "contradicted", "unstable", "input", "model", "calibrated",
                                  "reference", "n/a")
assert set(VERDICT_ORDER) == set(VERDICTS), "VERDICT_ORDER must cover claims.VERDICTS"


@dataclass(frozen=True)
class StudyReport:
    """One study's state and content. ``status`` is ``ok``, ``missing``,
    ``incomplete`` or ``stale``; ``problems`` says why when it is not ``ok`` (for a
    stale run: what changed). ``folder`` is the study folder as found below the given
    folders; ``overrides`` the ``--set`` lines of the run; ``config`` its
    ``effective_config.toml`` when there is one; ``config_diff`` the configuration keys
    whose value differs from the current defaults (``key: run -> now``)."""

    info: StudyInfo
    status: str
    problems: tuple[str, ...] = ()
    provenance: dict = field(default_factory=dict)
    table: pd.DataFrame | None = None
    verdicts: dict = field(default_factory=dict)
    figures: tuple[Path, ...] = ()
    csvs: tuple[Path, ...] = ()
    pdfs: tuple[Path, ...] = ()
    folder: Path | None = None
    overrides: tuple[str, ...] = ()
    config: Path | None = None
    config_diff: tuple[str, ...] = ()

    @property
    def rebuild(self) -> str:
        """The command line that (re)builds this study, as a pip user runs it."""
        folder = self.folder if self.folder is not None else Path(self.info.folder)
        cfg = f" --config {shlex.quote((folder / CONFIG).as_posix())}" if self.config else ""
        return f"pegvib-opt {self.info.command}{cfg} --out {shlex.quote(folder.as_posix())}"


@dataclass(frozen=True)
class Report:
    """Every study's :class:`StudyReport`, the folders searched (``root`` is the first),
    and the current code identity (commit and version) against which staleness was
    judged."""

    root: Path
    studies: tuple[StudyReport, ...]
    current_commit: str
    current_version: str
    base: Path = Path(".")
    dirs: tuple[Path, ...] = ()
