"""``optimise-placement``'s own options (private): ``--impact-law`` and ``--json``
taken out of the argument list, and the strict-JSON summary of a run."""

from __future__ import annotations

import math

from ..errors import ParameterError

__all__ = ["take_law_options", "json_summary"]


def take_law_options(argv: list[str]) -> tuple[list[str], bool]:
    """``--impact-law paper|stronge`` (= ``--set conditions.impact_law=...``) and
    ``--json`` (the summary as strict JSON on stdout) taken out of ``argv``."""
    out, as_json, i = [], False, 0
    while i < len(argv):
        a = argv[i]
        if a == "--impact-law" or a.startswith("--impact-law="):
            law = a.split("=", 1)[1] if "=" in a else (argv[i + 1] if i + 1 < len(argv) else "")
            i += 0 if "=" in a else 1
            if law not in ("paper", "stronge"):
                raise ParameterError(f"--impact-law must be one of paper, stronge (got {law!r})")
            out += ["--set", f'conditions.impact_law="{law}"']
        elif a == "--json":
            as_json = True
        else:
            out.append(a)
        i += 1
    return out, as_json


def _plain(v):
    """A JSON value: numpy scalars made plain, NaN and ±inf as None (strict JSON)."""
    v = v.item() if hasattr(v, "item") else v
    return None if isinstance(v, float) and not math.isfinite(v) else v


def json_summary(res) -> dict:
    """The placement optima (and both laws' comparison) as one strict-JSON dict."""
    def records(df):
        return None if df is None else [{k: _plain(v) for k, v in r.items()} for r in df.to_dict(orient="records")]

    return {"impact_law": res.get("impact_law"), "placement": records(res["placement"].drop(columns="starts",
                                                                                          errors="ignore")),
            "placement_law_comparison": records(res.get("placement_laws")),
            "configuration": records(res["configuration"]), "wall_time_s": _plain(res["wall_time_s"])}
