"""Inputs for the contract fuzzing (shared by tests/test_fuzz_inputs.py and
studies/fuzz_inputs.py): every numeric CLI option found from the parser itself (the
option types carry their ranges), every key of every study schema found from the
schema, bad and valid values for each, and an in-process runner that tells a clean
error from a traceback."""

from __future__ import annotations

import contextlib
import io
import math
import time
import traceback
import typing
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

# ---------------------------------------------------------------------------- CLI
# options whose valid range a single evaluation cannot use in full within the test's
# time: (command, option) -> (lo, hi) for the *valid* draws (bad draws use the full range)
VALID_SUBRANGE = {
    ("sweep-time", "--uncertainty-mm"): (1.0, 20.0),
    ("sweep-time", "--uncertainty-y-mm"): (1.0, 20.0),
    ("sweep-time", "--t-max-s"): (0.5, 20.0),
    ("sweep-time", "--omega-rad-s"): (0.5, 50.0),
    ("sweep-time", "--k"): (0.3, 3.0),
    ("sweep-time", "--resolution-mm"): (0.05, 0.5),
    ("sweep-time", "--tolerance-mm"): (1.0, 10.0),
    ("engage", "--t-max-s"): (0.5, 10.0),
    ("engage", "--sample-rate-hz"): (5.0, 200.0),
    ("engage", "--omega-rad-s"): (0.5, 8.0),
    ("engage", "--uncertainty-side-mm"): (4.0, 20.0),
    ("engage", "--x-mm"): (-5.0, 5.0),
    ("engage", "--y-mm"): (-5.0, 5.0),
    ("engage", "--k"): (0.5, 2.0),
    ("engage", "--h-t-mm"): (0.05, 0.6),
    ("impact", "--theta2-deg"): (10.0, 170.0),  # 0 and 180 are the singular arm
    ("impact", "--speed-m-s"): (0.001, 10.0),  # the peg must approach the chamfer
    ("impact", "--d3-m"): (-1.0, 1.0),
    # beyond these (other options at their defaults) the contact does not approach the
    # chamfer, or the paper's friction law adds kinetic energy: a ModelError unless
    # --allow-energy-gain (README, chapter 2 "Physics guard")
    ("impact", "--mu"): (0.0, 1.0),
    ("impact", "--mu-prime"): (0.0, 1.0),
    ("impact", "--theta1-dot-rad-s"): (-0.1, 100.0),
    ("impact", "--theta2-dot-rad-s"): (-0.4, 0.0),
    # search-time on the raster of FAST_ARGS: U wider than T, T wide enough for a 2 mm
    # spacing, a speed within the limits, limits the chamfer can stop; the budgets cap
    # the resolution and the spacing
    ("search-time", "--uncertainty-mm"): (3.0, 20.0),
    ("search-time", "--uncertainty-y-mm"): (3.0, 20.0),
    ("search-time", "--tolerance-mm"): (2.5, 4.5),
    ("search-time", "--speed-mm-s"): (1.0, 20.0),
    ("search-time", "--spacing-mm"): (0.5, 2.5),
    ("search-time", "--extend-mm"): (0.0, 3.0),
    ("search-time", "--max-speed-mm-s"): (20.0, 1000.0),
    ("search-time", "--max-accel-mm-s2"): (200.0, 1e5),
    ("search-time", "--max-jerk-mm-s3"): (5e3, 1e7),
    ("search-time", "--stop-delay-s"): (0.01, 0.5),
    ("search-time", "--sensor-rate-hz"): (10.0, 1000.0),
    ("search-time", "--insertion-speed-mm-s"): (1.0, 100.0),
    ("search-time", "--t-max-s"): (0.5, 10.0),
    ("search-time", "--coverage"): (0.5, 1.0),
    ("search-time", "--resolution-mm"): (0.05, 0.5),
    ("search-time", "--gaussian-sigma-mm"): (0.5, 10.0),
    # codesign-eval near the paper's design (a hole the arm reaches, parts that fit)
    ("codesign-eval", "--alpha-deg"): (30.0, 60.0),
    ("codesign-eval", "--chamfer-width-mm"): (1.0, 3.0),
    ("codesign-eval", "--omega-rad-s"): (1.0, 10.0),
    ("codesign-eval", "--k"): (0.8, 1.5),
    ("codesign-eval", "--hole-x-m"): (0.3, 0.6),
    ("codesign-eval", "--hole-y-m"): (0.2, 0.5),
}
#: extra arguments that keep a valid single evaluation short (and give search-time its
#: required family: a raster, which every search-time option may be combined with)
FAST_ARGS = {"sweep-time": ["--t-max-s", "5"], "engage": ["--t-max-s", "5"],
             "search-time": ["--path", "raster", "--spacing-mm", "2", "--t-max-s", "5",
                             "--no-bracket"],
             "codesign-eval": ["--hole-x-m", "0.5", "--hole-y-m", "0.4"]}  # no IPOPT


def fast_args(command: str, option: str) -> list[str]:
    """:data:`FAST_ARGS` of ``command`` without the pair that sets ``option``."""
    args = FAST_ARGS.get(command, [])
    out, i = [], 0
    while i < len(args):
        if args[i] == option:
            i += 2
            continue
        out.append(args[i])
        i += 1
    return out


@dataclass(frozen=True)
class CliOption:
    command: str
    option: str
    kind: str  # "real" or "int"
    lo: float | None
    hi: float | None
    lo_open: bool
    hi_open: bool


def cli_options() -> list[CliOption]:
    """Every numeric option of every single-evaluation subcommand, with its range."""
    from pegvib_opt.cli import build_parser

    out = []
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        for a in p._actions:
            b = getattr(a.type, "bounds", None)
            if b and a.option_strings:
                out.append(CliOption(name, a.option_strings[0], b["kind"], b["lo"], b["hi"],
                                     b["lo_open"], b["hi_open"]))
    return out


def bad_cli_texts(o: CliOption) -> list[str]:
    """Values every option must refuse (exit 2, one line naming it)."""
    vals = ["nan", "inf", "-inf", "abc", "", "1e400", "0x10", "1,5"]
    if o.kind == "int":
        vals += ["1.5", "1e3", "2.0", "true"]
    if o.lo is not None:
        vals.append(repr(o.lo - max(1.0, abs(o.lo))))
        if o.lo_open:
            vals.append(repr(float(o.lo)))
    if o.hi is not None:
        vals.append(repr(o.hi * 10 + 1 if o.hi > 0 else o.hi + 1))
        if o.hi_open:
            vals.append(repr(float(o.hi) if o.kind == "real" else int(o.hi)))
    return vals


@dataclass
class Outcome:
    code: int | None
    stdout: str
    stderr: str
    seconds: float
    traceback: str | None

    @property
    def clean_error(self) -> bool:
        lines = self.stderr.strip().splitlines()
        return (self.code == 2 and self.traceback is None and len(lines) == 1
                and "Traceback" not in self.stderr)


def run_cli(argv: list[str]) -> Outcome:
    """``pegvib-opt argv`` in-process: exit code, output, time, traceback if any."""
    from pegvib_opt.cli import main

    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    tb = None
    code: int | None
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        except Exception:  # noqa: BLE001 - that is what we look for
            tb = traceback.format_exc()
            code = None
    return Outcome(code, out.getvalue(), err.getvalue(), time.perf_counter() - t0, tb)


# ---------------------------------------------------------------------------- study files
@dataclass(frozen=True)
class Leaf:
    study: str
    path: tuple[str, ...]
    default: Any
    kind: str  # real, int, bool, choice, str, list, optreal
    lo: float | None
    hi: float | None
    choices: tuple[str, ...] = ()

    @property
    def key(self) -> str:
        return ".".join(self.path)


def _bounds(info) -> tuple[float | None, float | None]:
    lo = hi = None
    metas = list(info.metadata)
    ann = info.annotation
    for a in typing.get_args(ann):  # Optional[Annotated[...]] keeps its bounds inside
        metas += list(getattr(a, "__metadata__", ()))
        for b in typing.get_args(a):
            metas += list(getattr(b, "__metadata__", ()))
    for m in metas:
        for attr in ("gt", "ge"):
            if getattr(m, attr, None) is not None:
                lo = getattr(m, attr)
        for attr in ("lt", "le"):
            if getattr(m, attr, None) is not None:
                hi = getattr(m, attr)
        for sub in getattr(m, "metadata", ()) or ():
            for attr in ("gt", "ge"):
                if getattr(sub, attr, None) is not None:
                    lo = getattr(sub, attr)
            for attr in ("lt", "le"):
                if getattr(sub, attr, None) is not None:
                    hi = getattr(sub, attr)
    return lo, hi


def _literals(ann) -> tuple[str, ...]:
    if typing.get_origin(ann) is typing.Literal:
        return tuple(typing.get_args(ann))
    return tuple(x for a in typing.get_args(ann) for x in _literals(a))


def schema_leaves(study: str) -> list[Leaf]:
    """Every scalar key of a study schema (named tables through their default entries)."""
    from pegvib_opt.schemas import schema, study_defaults

    out: list[Leaf] = []

    def walk(model: type[BaseModel], values: dict, path: tuple[str, ...]) -> None:
        for name, info in model.model_fields.items():
            v = values.get(name)
            ann = info.annotation
            inner = _model_in(ann)
            p = path + (name,)
            if inner is not None and typing.get_origin(ann) is dict:
                for k, sub in (v or {}).items():
                    walk(inner, {**study_defaults_of(inner), **sub}, p + (k,))
                continue
            if inner is not None:
                walk(inner, v or {}, p)
                continue
            lo, hi = _bounds(info)
            lits = _literals(ann)
            if isinstance(v, bool):
                kind = "bool"
            elif lits and isinstance(v, str):
                kind = "choice"
            elif isinstance(v, str):
                kind = "str"
            elif isinstance(v, list):
                kind = "list"
            elif isinstance(v, int):
                kind = "int"
            elif v is None:
                kind = "optreal"
            else:
                kind = "real"
            out.append(Leaf(study, p, v, kind, lo, hi, lits))

    walk(schema(study), study_defaults(study), ())
    return out


def study_defaults_of(model: type[BaseModel]) -> dict:
    return model().model_dump()


def _model_in(ann) -> type[BaseModel] | None:
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    for a in typing.get_args(ann):
        m = _model_in(a)
        if m is not None:
            return m
    return None


def bad_study_values(leaf: Leaf) -> list[Any]:
    """Values the schema must refuse for this key."""
    common: list[Any] = [{"x": 1}]
    if leaf.kind in ("real", "optreal"):
        vals = ["4", True, math.nan, math.inf, -math.inf, [1.0]]
    elif leaf.kind == "int":
        vals = [1.5, float(leaf.default) + 0.0, str(leaf.default), True, math.nan]
    elif leaf.kind == "bool":
        vals = ["no", "true", 0, 1, 1.0]
    elif leaf.kind == "choice":
        vals = ["zz-not-a-choice", True, [1]]
    elif leaf.kind == "str":
        vals = [3, True, 1.5]
    else:  # list
        vals = ["x", [["x"]], ["x"] * max(1, len(leaf.default)), True]
    if leaf.kind in ("real", "optreal", "int"):
        if leaf.lo is not None:
            vals.append(type(leaf.lo)(leaf.lo - max(1, abs(leaf.lo))) if leaf.kind == "int"
                        else float(leaf.lo) - max(1.0, abs(float(leaf.lo))))
        if leaf.hi is not None:
            vals.append(int(leaf.hi * 10 + 1) if leaf.kind == "int" else float(leaf.hi) * 10 + 1)
    return vals + common


def with_value(study: str, leaf: Leaf, value: Any) -> dict:
    """A study file (as parsed TOML) that is the defaults with one key changed."""
    from pegvib_opt.schemas import study_defaults

    cfg = study_defaults(study)
    node = cfg
    for p in leaf.path[:-1]:
        node = node.setdefault(p, {})
    node[leaf.path[-1]] = value
    return _drop_none(cfg)


def _drop_none(d):
    if isinstance(d, dict):
        return {k: _drop_none(v) for k, v in d.items() if v is not None}
    return d


def iter_bad_study_cases(study: str) -> Iterator[tuple[Leaf, Any]]:
    for leaf in schema_leaves(study):
        for v in bad_study_values(leaf):
            yield leaf, v
