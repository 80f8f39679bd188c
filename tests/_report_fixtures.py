"""Study folders for the report tests, written the way a study writes them: figures and
tables, ``provenance.json`` stamped with the current code identity, an
``effective_config.toml`` with its ``--set`` header, and ``manifest.json`` last."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from pegvib_opt import __version__  # noqa: E402
from pegvib_opt.runs import _io  # noqa: E402
from pegvib_opt.runs.identity import code_version  # noqa: E402
from pegvib_opt.schemas import effective_config_toml, study_defaults  # noqa: E402


def impact_like(folder: Path, *, sets: dict | None = None, manifest: bool = True,
                commit: str = "abc123", version: str | None = None, code: str | None = None,
                figsize=(7.0, 4.5), rows: int = 6) -> Path:
    """A chapter-2 study folder (any name) with claims.csv, the two key figures (PNG +
    PDF, 7-inch wide as the house style makes them) and the effective configuration."""
    sets = {"grid.n": 9} if sets is None else sets
    folder.mkdir(parents=True)
    verdicts = ["contradicted", "holds", "input", "reproduced", "partly", "close"]
    pd.DataFrame({
        "claim": [f"claim {i}: a statement of the paper about Pn and γ" for i in range(rows)],
        "paper": ["Section 2.5, Figs 2.9-2.10"] * rows,
        "ours": ["max deviation from a line 4.7e-16 of the range"] * rows,
        "verdict": [verdicts[i % len(verdicts)] for i in range(rows)],
        "rule": ["qualitative"] * rows,
        "reason": ["a long reason " * 12] * rows}).to_csv(folder / "claims.csv", index=False)
    for stem in ("fig2_09_Pn", "fig2_10_gamma"):
        fig, ax = plt.subplots(figsize=figsize)
        ax.plot([0, 1, 2], [0, 1, 4], label="Pn")
        ax.set_xlabel("e")
        ax.legend()
        for ext in ("png", "pdf"):
            fig.savefig(folder / f"{stem}.{ext}", dpi=100)
        plt.close(fig)
    cfg = study_defaults("impact")
    for k, v in sets.items():
        sec, key = k.split(".")
        cfg[sec][key] = v
    header = ("Effective configuration of study-impact: impact.toml"
              + "".join(f"\n  --set {k}={v}" for k, v in sets.items())
              + "\nEvery key, defaults filled in; rerun with --config on this file.")
    (folder / "effective_config.toml").write_text(effective_config_toml("impact", cfg,
                                                                        header=header))
    (folder / "provenance.json").write_text(json.dumps(
        {"study": "study-impact", "git_commit": commit,
         "package_version": __version__ if version is None else version,
         "code_version": code_version() if code is None else code,
         "created_utc": "2026-12-14T10:00:00+00:00", "wall_time_s": 1.0, "seeds": {"a": 1},
         "parameters": cfg}))
    if manifest:
        _io.write_manifest(folder, files=[p for p in folder.iterdir()
                                          if p.name != "manifest.json"])
    return folder
