"""Helpers of the integrity tests (not a test module): a tiny frequency-ratio study
file, its TOML text, and a child-process entry that can stop inside a file write.

``python tests/integrity_study.py CONFIG OUT [PAUSE_AT_WRITE]`` runs the study with
short Optuna heartbeats (1 s, stale after 2 s); with PAUSE_AT_WRITE = n it cuts the
n-th output's temporary file to half, prints ``MIDWRITE`` and sleeps, so the test can
SIGKILL it in the middle of a write.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def tiny_config() -> dict:
    from pegvib_opt.config import load_toml

    cfg = load_toml(ROOT / "studies" / "frequency_ratio.toml")
    for m in cfg["maps"].values():
        m["k"] = [m["k"][0], m["k"][1], 0.1]
        m["theta_deg"] = [m["theta_deg"][0], m["theta_deg"][1], 45.0]
    cfg["coverage_map"].update({"k": [1.1, 1.2, 0.1], "theta_deg": [0.0, 60.0, 60.0]})
    cfg["ratio"].update({"ratios": [2.5, 3.5], "ratio_step": 0.5, "k": [0.8, 1.3, 0.1]})
    cfg["optuna"].update({"ratios": [3.0], "n_trials": 10, "grid_k_step": 0.25,
                          "grid_theta_step_deg": 90.0})
    cfg["sweep"]["resolution_div"] = 8
    cfg["run"]["n_jobs"] = 1
    # few figures (drawing dominates a tiny study): two maps, no coverage map, two paths
    cfg["maps"] = {name: cfg["maps"][name] for name in ("fig3_8", "fig3_10")}
    cfg["coverage_map"]["enabled"] = False
    cfg["paths"]["k"] = [1.0, 1.1]
    return cfg


def _val(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    return repr(v)


def to_toml(cfg: dict) -> str:
    """TOML text of a study config (tables of scalars/lists, one level of sub-tables)."""
    lines = []
    for sec, table in cfg.items():
        subs = {k: v for k, v in table.items() if isinstance(v, dict)}
        plain = {k: v for k, v in table.items() if not isinstance(v, dict)}
        if plain or not subs:
            lines.append(f"[{sec}]")
            lines += [f"{k} = {_val(v)}" for k, v in plain.items()]
        for name, sub in subs.items():
            lines.append(f"[{sec}.{name}]")
            lines += [f"{k} = {_val(v)}" for k, v in sub.items()]
    return "\n".join(lines) + "\n"


def write_config(path: Path, cfg: dict) -> Path:
    path.write_text(to_toml(cfg))
    return path


def _pause_at(n: int, out: str) -> None:
    from pegvib_opt.runs import _io

    orig = _io.atomic_write
    count = {"i": 0}

    def atomic_write(path, write):
        def cut(tmp):
            write(tmp)
            if Path(path).name.startswith(".") or \
                    Path(path).parent.resolve() != Path(out).resolve():
                return  # caches and sidecars: count only the study's outputs
            count["i"] += 1
            if count["i"] == n:
                data = tmp.read_bytes()
                tmp.write_bytes(data[: len(data) // 2])
                print("MIDWRITE", path, flush=True)
                time.sleep(60)

        return orig(path, cut)

    _io.atomic_write = atomic_write


if __name__ == "__main__":
    from pegvib_opt.runs import optuna_storage

    optuna_storage.HEARTBEAT_INTERVAL_S = 1
    optuna_storage.GRACE_PERIOD_S = 2
    if len(sys.argv) > 3:
        _pause_at(int(sys.argv[3]), sys.argv[2])
    from pegvib_opt.workflows.frequency_ratio import main

    raise SystemExit(main(["--config", sys.argv[1], "--out", sys.argv[2], "--no-progress"]))
