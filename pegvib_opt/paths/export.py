"""Export a search path to the robot: a time-stamped Cartesian trajectory at a
controller rate, checked against the limits on the very samples written.

Files (all in one output folder, names fixed — nothing read from a study names a file):

* ``path.csv`` — ``t_s, x_m, y_m, vx_m_s, vy_m_s, ax_m_s2, ay_m_s2``: the offsets of the
  tolerance centre from the taught point (the nominal hole position C_t), SI;
* ``path.json`` — the same samples, the family and its parameters, the limits they were
  checked under (SI), the stop rule, and the check of the exported samples;
* ``path.script`` — a URScript program: ``servoj`` through the offsets about the pose
  taught at its start (the tool frame's x-y plane), one command per sample period, the
  stop-rule parameters in comments.

The check of the samples (:func:`check_samples`) treats them as the robot will: velocity
and acceleration linear between samples, jerk the slope of that acceleration, the stop
window's travel integrated from the sampled velocity — the same
:meth:`~pegvib_opt.paths.RobotLimits.report` as every path. A path over the limits is
refused before anything is written.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path as _FsPath
from typing import Any

import numpy as np

from .. import _validate as _v
from ..errors import ParameterError
from .base import TabulatedPath, check_budget
from .limits import LimitReport, RobotLimits

__all__ = ["export_path", "sample_path", "check_samples", "read_exported_csv",
           "COLUMNS", "safe_label"]

COLUMNS = ("t_s", "x_m", "y_m", "vx_m_s", "vy_m_s", "ax_m_s2", "ay_m_s2")
_MAX_RATE_HZ = 10_000.0


def safe_label(text: Any, max_len: int = 80) -> str:
    """``text`` with every character outside printable ASCII (newlines, control
    characters, anything else) replaced by ``_``, at most ``max_len`` long: a label from a
    study file can then not break out of a URScript comment line. (No label ever names
    a file.)"""
    s = re.sub(r"[^\x20-\x7e]", "_", str(text))
    return s[:max_len]


def sample_path(path, *, rate_hz: float = 500.0, t_end_s: float | None = None) -> dict:
    """The path at ``rate_hz`` over [0, t_end_s] (default: its duration; a periodic path
    needs ``t_end_s``), the end included: a dict of the :data:`COLUMNS` arrays."""
    rate = _v.in_range("rate_hz", rate_hz, 0.0, _MAX_RATE_HZ, lo_open=True, unit="Hz")
    d = getattr(path, "duration_s", math.inf)
    if t_end_s is None:
        if not math.isfinite(d):
            raise ParameterError("t_end_s must be given for a periodic path (it never ends)")
        t_end = float(d)
    else:
        t_end = _v.positive("t_end_s", t_end_s)
    dt = 1.0 / rate
    n = check_budget(int(math.floor(t_end / dt + 1e-9)) + 1, f"exporting {t_end:g} s at {rate:g} Hz")
    t = np.arange(n) * dt
    if t_end - t[-1] > 1e-9 * dt:
        t = np.append(t, t_end)  # the end of the motion is a sample
    x, y = path.position(t)
    vx, vy = path.velocity(t)
    ax, ay = path.acceleration(t)
    cols = (t, x, y, vx, vy, ax, ay)
    return {k: np.asarray(v, float) for k, v in zip(COLUMNS, cols, strict=True)}


def check_samples(samples: dict, limits: RobotLimits) -> LimitReport:
    """Every limit on exported samples (velocity and acceleration linear between them,
    jerk the slope of that acceleration), over the samples' time span."""
    s = {k: _v.finite_array(k, samples[k]).ravel() for k in COLUMNS}
    tab = TabulatedPath("export", {}, *(s[k] for k in COLUMNS))
    return limits.report(tab, t_end_s=float(s["t_s"][-1]))


def _limits_si(lim: RobotLimits) -> dict[str, Any]:
    return {"max_speed_m_s": lim.max_speed_m_s, "max_accel_m_s2": lim.max_accel_m_s2,
            "max_jerk_m_s3": lim.max_jerk_m_s3, "stop_delay_s": lim.stop_delay_s,
            "sensor_rate_hz": lim.sensor_rate_hz, "capture_diameter_m": lim.capture_diameter_m,
            "insertion_speed_m_s": lim.insertion_speed_m_s,
            "chamfer_width_m": lim.chamfer.width_m, "chamfer_height_m": lim.chamfer.height_m,
            "chamfer_angle_from_face_rad": lim.chamfer.angle_from_face_rad,
            "stop_rule": lim.stop_rule, "name": safe_label(lim.name),
            "design_speed_m_s": lim.design_speed_m_s}


def limits_from_si(d: dict) -> RobotLimits:
    """The :class:`RobotLimits` of a ``path.json``'s ``limits`` (inverse of the export)."""
    from ..geometry import Chamfer

    keys = ("max_speed_m_s", "max_accel_m_s2", "max_jerk_m_s3", "stop_delay_s",
            "sensor_rate_hz", "capture_diameter_m", "insertion_speed_m_s", "stop_rule", "name")
    return RobotLimits(**{k: d[k] for k in keys},
                       chamfer=Chamfer(d["chamfer_width_m"], d["chamfer_height_m"]))


def _stop_rule(lim: RobotLimits) -> dict[str, Any]:
    return {"rule": lim.stop_rule, "stop_delay_s": lim.stop_delay_s,
            "sensor_rate_hz": lim.sensor_rate_hz, "window_s": lim.stop_window_s,
            "travel_limit_m": lim.stop_travel_limit_m,
            "capture_diameter_m": lim.capture_diameter_m,
            "description": {
                "paper": "stop within t_d of detection; travel in t_d <= D (Eq 3.7')",
                "capture": "detect within 1/f_s, stop t_d later; travel in that window "
                           "<= D/sqrt(2) (Eq 3.7''; exact for axis-aligned motion)",
                "capture_strict": "every hit stops inside the capture circle, any "
                                  "direction of motion (Eq 3.7''')"}[lim.stop_rule]}


def export_path(path, limits: RobotLimits, out_dir, *, rate_hz: float = 500.0,
                t_end_s: float | None = None, meta: dict | None = None) -> dict[str, _FsPath]:
    """Write ``path.csv``, ``path.json`` and ``path.script`` for ``path`` into ``out_dir``
    (created) and return their paths. The samples are checked against ``limits``
    first (:func:`check_samples`); a violation is refused (:class:`LimitViolation`)
    and nothing is written. ``meta`` (family, parameters, scene; labels are
    sanitised) goes into the JSON and the script's comments."""
    from .limits import LimitViolation

    if not isinstance(limits, RobotLimits):
        raise ParameterError("limits must be a RobotLimits")
    smp = sample_path(path, rate_hz=rate_hz, t_end_s=t_end_s)
    rep = check_samples(smp, limits)
    bad = rep.violations()
    if bad:
        raise LimitViolation("the exported samples violate the robot limits: " + "; ".join(bad))
    out = _FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    info = {k: (safe_label(v) if isinstance(v, str) else v)
            for k, v in dict(meta or {}).items()}
    files = {"csv": out / "path.csv", "json": out / "path.json", "script": out / "path.script"}
    arr = np.column_stack([smp[k] for k in COLUMNS])
    header = ",".join(COLUMNS)
    np.savetxt(files["csv"], arr, delimiter=",", header=header, comments="", fmt="%.12g")
    doc = {"format": "pegvib_opt exported search path, SI units, offsets from the taught "
                     "point (the nominal hole position)",
           "family": safe_label(getattr(path, "family", "path")),
           "meta": info, "rate_hz": float(rate_hz), "n_samples": int(arr.shape[0]),
           "duration_s": float(smp["t_s"][-1]),
           "limits": _limits_si(limits), "stop_rule": _stop_rule(limits),
           "check": {"ok": True, **{k: v for k, v in rep.to_dict().items()}},
           "samples": {k: smp[k].tolist() for k in COLUMNS}}
    files["json"].write_text(json.dumps(doc, allow_nan=False) + "\n")
    files["script"].write_text(_urscript(smp, limits, doc, rate_hz))
    return files


def _urscript(smp: dict, lim: RobotLimits, doc: dict, rate_hz: float) -> str:
    sr = doc["stop_rule"]
    dt = 1.0 / float(rate_hz)
    lines = [
        "# pegvib_opt search path as URScript (generated; edit the teach step only)",
        f"# family: {doc['family']}; {doc['n_samples']} samples at {rate_hz:g} Hz, "
        f"{doc['duration_s']:.6g} s",
        "# offsets (m) of the tolerance centre from the taught pose, in the tool's x-y plane",
        f"# stop rule: {safe_label(sr['rule'])} - {safe_label(sr['description'], 200)}",
        f"#   stop_delay_s = {lim.stop_delay_s:.6g}; sensor_rate_hz = {lim.sensor_rate_hz:.6g}; "
        f"window_s = {lim.stop_window_s:.6g}",
        f"#   travel_limit_m = {lim.stop_travel_limit_m:.6g}; capture_diameter_m = "
        f"{lim.capture_diameter_m:.6g}",
        f"# limits (SI): max_speed_m_s = {lim.max_speed_m_s:.6g}; max_accel_m_s2 = "
        f"{lim.max_accel_m_s2:.6g}; max_jerk_m_s3 = "
        f"{'none' if lim.max_jerk_m_s3 is None else format(lim.max_jerk_m_s3, '.6g')}",
        f"# checked on these samples: peak speed {doc['check']['peak_speed_mm_s']:.6g} mm/s, "
        f"peak accel {doc['check']['peak_accel_mm_s2']:.6g} mm/s^2",
        "# On engagement (force drop) stop the program: the stop rule above assumes the",
        "# table stops stop_delay_s after detection.",
        "def pegvib_search():",
        "  # teach: jog to the nominal hole position C_t before starting",
        "  taught = get_actual_tcp_pose()",
    ]
    for x, y in zip(smp["x_m"], smp["y_m"], strict=True):
        lines.append(f"  servoj(get_inverse_kin(pose_trans(taught, p[{x:.9f}, {y:.9f}, 0, 0, 0, "
                     f"0])), 0, 0, {dt:.6g}, 0.1, 300)")
    lines += ["  stopj(2.0)", "end", "pegvib_search()", ""]
    return "\n".join(lines)


def read_exported_csv(path) -> dict:
    """The columns of an exported ``path.csv`` (for re-checking)."""
    p = _FsPath(path)
    with p.open() as fh:
        header = fh.readline().strip().split(",")
    if tuple(header) != COLUMNS:
        raise ParameterError(f"{p.name} must have the columns {','.join(COLUMNS)} "
                             f"(got {','.join(header)})")
    arr = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    return {k: arr[:, i] for i, k in enumerate(COLUMNS)}
