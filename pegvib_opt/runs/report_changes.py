"""What changed since a run was made, for the report (:mod:`pegvib_opt.runs.report`):
whether other code made it (:func:`_changed`: package version, git commit, code
version) and which configuration keys differ from the current defaults
(:func:`_config_diff`)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any


def _changed(prov: dict, commit: str, version: str, code: str) -> tuple[bool, list[str]]:
    """Whether the code that made a run differs from the current code, and what
    differs. Judged by ``code_version`` (package version + hash of the package's
    source) when the provenance has it, else by git commit (a commit that changed only
    docs or tests does not make results stale when the code version is recorded)."""
    made_code = str(prov.get("code_version", "") or "")
    made = str(prov.get("git_commit", "") or "")
    pv = str(prov.get("package_version", "") or "")
    if made_code and code:
        stale = made_code != code
    elif commit not in ("", "unknown") and made:
        stale = made.split("-")[0] != commit.split("-")[0]
    else:
        stale = bool(version and pv and pv != version)
    if not stale:
        return False, []
    out = []
    if version and pv and pv != version:
        out.append(f"package version: made by {pv}, current is {version}")
    if made and commit not in ("", "unknown") and made.split("-")[0] != commit.split("-")[0]:
        out.append(f"git commit: made at {made[:12]}, current is {commit[:12]}")
    if made_code and code and made_code != code:
        out.append(f"code version (package source hash): made by {made_code}, current is {code}")
    return True, out or ["made by other code than the current one"]


def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(d, Mapping):
        return {prefix: d}
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping) and v:
            out.update(_flatten(v, key))
        else:
            out[key] = v
    return out


def _short(v: Any) -> str:
    r = json.dumps(v, default=str) if not isinstance(v, str) else repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def _config_diff(run_cfg: Mapping | None, now: Mapping | None,
                 overrides: Sequence[str]) -> tuple[str, ...]:
    """Keys whose value in the run's configuration differs from ``now`` (the current
    defaults), each ``key: run -> now``, marked when the run set it with ``--set``."""
    if not isinstance(run_cfg, Mapping) or not isinstance(now, Mapping):
        return ()
    a, b = _flatten(run_cfg), _flatten(now)
    set_keys = {o.partition("=")[0].strip() for o in overrides}
    out = []
    for k in sorted(set(a) | set(b)):
        if k in a and k in b and a[k] == b[k]:
            continue
        if k in b and b[k] is None and k not in a:  # "unset" keys are omitted from the file
            continue
        ra = _short(a[k]) if k in a else "(absent)"
        rb = _short(b[k]) if k in b else "(no such key now)"
        how = " (--set)" if k in set_keys else ""
        out.append(f"{k}: {ra} -> {rb}{how}")
    return tuple(out)
