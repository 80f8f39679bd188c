"""Provenance stamps for study outputs (package version, git commit, parameters, seeds, wall time)."""

from __future__ import annotations

import datetime as _dt
import json
import platform
import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["Provenance", "git_commit", "write_provenance"]


def git_commit(cwd: str | Path | None = None) -> str:
    """The current git commit (with ``-dirty`` when the tree has changes), or ``"unknown"``."""
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, check=True,
            timeout=10,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=cwd,
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout.strip()
        return sha + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for mod in ("numpy", "pandas", "optuna", "casadi", "cvxpy", "numba", "joblib", "matplotlib"):
        m = sys.modules.get(mod)
        if m is not None:
            out[mod] = getattr(m, "__version__", "?")
    return out


@dataclass(frozen=True)
class Provenance:
    """What produced a results folder. ``wall_time_s`` is the study's elapsed wall-clock time."""

    study: str
    parameters: Mapping[str, Any]
    seeds: Mapping[str, int] = field(default_factory=dict)
    wall_time_s: float = 0.0
    package_version: str = ""
    code_version: str = ""
    git_commit: str = ""
    created_utc: str = ""
    versions: Mapping[str, str] = field(default_factory=dict)
    platform: str = ""

    @classmethod
    def stamp(
        cls,
        study: str,
        parameters: Mapping[str, Any],
        *,
        seeds: Mapping[str, int] | None = None,
        wall_time_s: float = 0.0,
    ) -> Provenance:
        from .. import __version__
        from .identity import code_version

        return cls(
            study=study,
            parameters=dict(parameters),
            seeds=dict(seeds or {}),
            wall_time_s=float(wall_time_s),
            package_version=__version__,
            code_version=code_version(),
            git_commit=git_commit(Path(__file__).resolve().parent),
            created_utc=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            versions=_versions(),
            platform=f"{platform.system()} {platform.machine()}",
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "study": self.study,
            "package_version": self.package_version,
            "code_version": self.code_version,
            "git_commit": self.git_commit,
            "created_utc": self.created_utc,
            "wall_time_s": round(self.wall_time_s, 3),
            "seeds": dict(self.seeds),
            "parameters": dict(self.parameters),
            "versions": dict(self.versions),
            "platform": self.platform,
        }


def write_provenance(out_dir: str | Path, prov: Provenance) -> Path:
    """Write ``provenance.json`` into ``out_dir`` (atomically) and return its path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    from . import _io
    from .optuna_storage import redact_tree

    return _io.write_text(out / "provenance.json",  # no storage password in any file
                          json.dumps(redact_tree(prov.to_dict()), indent=2, default=str) + "\n")
