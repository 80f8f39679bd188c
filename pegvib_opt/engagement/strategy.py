"""The force-based engagement strategy of paper 4.4 (flowchart Fig 4.4) as a
controller that sees only sensor samples (:class:`~.protocol.Observation`); it
imports only :mod:`.protocol`, never the simulator.

The ten steps, as implemented (one sensor sample at a time):

1. Move the peg down to the preset target h_t below the nominal surface
   (h_t < (280/42)·0.1 mm = 0.67 mm so that the force stays below 280 N).
2. When the move is done, read f_z: if it is zero (below ``zero_force_n``) the
   position error is within the tolerance → Step 10.
3. If f_z > F_z,s (the peak-to-valley safe value) → Step 4, else → Step 5.
4. Move up h1 = c33 [f_z − (1 − s) F_z,s] (Eq 4.3) to reduce the force (Problem 2).
5. Start (or resume) the table's sweep — one "search movement".
6. Monitor f_z each sample until it is zero.
7. Stop the table (the stop takes effect t_d later; wait until it has stopped).
8. Move down h2 = 2 r sin γ_max: the height difference between the lowest and
   highest points of a bottom face tilted by the largest expected angular error
   γ_max (Fig 4.5).
9. Read f_z: zero → the peg is really inside the chamfer mouth → Step 10;
   otherwise the detection was false (Problem 1) → back to Step 3.
10. Insert (commit).

Readings (the text allows more than one; each is a named option, the study runs all):

* ``step9_return`` — where Step 9's "Otherwise the search process continues by
  going back to Step 3" (paper 4.4) resumes from. ``"literal"``: from the height
  reached by the Step-8 move-down (the peg stays h2 lower; each false detection
  lowers the search by h2 − h1, so it ratchets down to the robot's depth limit).
  ``"stop_height"``: the peg first moves back up by h2 to the height at which the
  table stopped (Step 7), then Step 3 — the h2 move-down is a probe, undone when it
  fails. The default is ``"stop_height"``: it is the reading under which the bench
  reproduces what the paper reports (every one of the 8 start points engages, "this
  method assures that engagement always succeeds ... and that the vertical force does
  not exceed the maximum allowed during the search phase", ch. 5); the literal
  reading is reported beside it.
* ``zero_force_n`` — "Once the sensor detects that the insertion force is equal to
  zero" (Steps 2, 6, 9): a noisy sensor never reads exactly zero, so "zero" is f_z
  below this threshold (default 5 N = 5σ of the 1 N sensor noise).

Ablations: ``move_up=False`` skips Step 4 (the peg keeps the full Step-1 force
during the search); ``verify_h2=False`` skips Steps 8–9 (every zero-force
detection is trusted).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import _validate as _v
from ..errors import ParameterError
from ..units import MM as _MM
from .protocol import Command, Event, Observation

__all__ = ["StrategyParams", "ForceStrategy", "move_up_h1", "verification_depth_h2",
           "STEP9_RETURNS"]

#: Readings of Step 9's "going back to Step 3" (see the module docstring).
STEP9_RETURNS = ("literal", "stop_height")



def move_up_h1(fz_n: float, f_zs_n: float, safety_factor: float, c33_m_per_n: float) -> float:
    """Eq 4.3: h1 = c33 [f_z − (1 − s) F_z,s] (m), never negative."""
    fz = _v.finite("fz_n", fz_n)
    fzs = _v.positive("f_zs_n", f_zs_n)
    s = _v.in_range("safety_factor", safety_factor, 0.0, 1.0)
    c33 = _v.positive("c33_m_per_n", c33_m_per_n)
    return max(0.0, c33 * (fz - (1.0 - s) * fzs))


def verification_depth_h2(peg_radius_m: float, angular_error_rad: float) -> float:
    """Fig 4.5: h2 = 2 r sin γ, the height span of a bottom face of radius r tilted by γ (m)."""
    r = _v.positive("peg_radius_m", peg_radius_m)
    g = _v.in_range("angular_error_rad", angular_error_rad, 0.0, math.pi / 4, unit="rad")
    return 2.0 * r * math.sin(g)


@dataclass(frozen=True)
class StrategyParams:
    """Controller settings (SI). Defaults and why:

    * ``h_t_m`` 0.3 mm: below the 0.67 mm limit with room for the unlevel surface
      (F_z,s/k ≈ 0.1 mm) and the search; about 126 N at first contact on a level spot.
    * ``f_zs_n`` 42 N: the paper's safe value; the workflow replaces it by the value
      measured on the bench with the contact-force experiment (as the paper did).
    * ``safety_factor`` s = 0.2: the force after the move-up, (1 − s) F_z,s ≈ 34 N,
      is high enough that a drop of the surface by (1 − s)F_z,s/k ≈ 0.08 mm along the
      sweep does not lift the peg off (start points are mid-range, so the sweep sees at
      most about half the 0.1 mm height span below them), and low enough that the
      largest force during the search, ≈ (2 − s) F_z,s, is a quarter of 280 N.
    * ``c33_m_per_n``: the compliance in Eq 4.3. Default the paper's effective
      (series) compliance, 0.1 mm per 42 N, which the workflow replaces by the value
      a press test into the flat surface identifies. The mount's own c33 is the
      alternative (the study shows both): in series with the contact it lifts only
      c33/(c33 + r²c44 + 1/k_c) ≈ 80 % of the way, so the force after the lift stays
      near F_z,s instead of (1 − s) F_z,s.
    * ``angular_error_max_rad`` 1°: bound on the angle between the peg's bottom face
      and the top surface: surface tilt (≈ 0.43°) + peg misalignment (0.1°) + mount
      rotation under load (≲ 0.3°), with margin. h2 = 2 r sin 1° ≈ 0.44 mm.
    * ``zero_force_n`` 5 N: "force equal to zero" with 1 N sensor noise (5σ).
    * ``step9_return`` "stop_height": the reading of Step 9's return to Step 3 (module
      docstring; "literal" is the alternative).
    """

    h_t_m: float = 0.3e-3
    f_zs_n: float = 42.0
    safety_factor: float = 0.2
    c33_m_per_n: float = 0.1e-3 / 42.0  # the paper's effective compliance, 0.1 mm per 42 N
    angular_error_max_rad: float = math.radians(1.0)
    peg_radius_m: float = 12.65e-3
    zero_force_n: float = 5.0
    move_up: bool = True
    verify_h2: bool = True
    step9_return: str = "stop_height"

    def __post_init__(self) -> None:
        h = _v.positive("h_t_m", self.h_t_m)
        if h >= 0.67e-3:
            raise ParameterError(f"h_t_m must be < 0.67 mm = (280/42)*0.1 mm (got {h / _MM:g} mm)")
        object.__setattr__(self, "h_t_m", h)
        object.__setattr__(self, "f_zs_n", _v.positive("f_zs_n", self.f_zs_n))
        object.__setattr__(self, "safety_factor",
                           _v.in_range("safety_factor", self.safety_factor, 0.0, 1.0))
        object.__setattr__(self, "c33_m_per_n", _v.positive("c33_m_per_n", self.c33_m_per_n))
        object.__setattr__(self, "angular_error_max_rad",
                           _v.in_range("angular_error_max_rad", self.angular_error_max_rad,
                                       0.0, math.pi / 4, unit="rad"))
        object.__setattr__(self, "peg_radius_m", _v.positive("peg_radius_m", self.peg_radius_m))
        object.__setattr__(self, "zero_force_n", _v.positive("zero_force_n", self.zero_force_n))
        if self.step9_return not in STEP9_RETURNS:
            raise ParameterError(f"step9_return must be one of {', '.join(STEP9_RETURNS)} "
                                 f"(got {self.step9_return!r})")
        for name in ("move_up", "verify_h2"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"{name} must be true or false")

    @property
    def h2_m(self) -> float:
        return verification_depth_h2(self.peg_radius_m, self.angular_error_max_rad)

    def replace(self, **changes) -> StrategyParams:
        kw = {f: getattr(self, f) for f in self.__dataclass_fields__}
        kw.update(changes)
        return StrategyParams(**kw)


class ForceStrategy:
    """The Fig 4.4 flowchart as a sample-driven state machine (one per trial)."""

    def __init__(self, params: StrategyParams | None = None) -> None:
        self.p = params or StrategyParams()
        self.state = "start"
        self.step_log: list[tuple[float, int]] = []

    def _zero(self, obs: Observation) -> bool:
        return obs.wrench[2] < self.p.zero_force_n

    def _step3(self, obs: Observation, z_now: float) -> Command:
        p = self.p
        fz = float(obs.wrench[2])
        if p.move_up and fz > p.f_zs_n:
            h1 = move_up_h1(fz, p.f_zs_n, p.safety_factor, p.c33_m_per_n)
            self.state = "lifting"
            return Command(z_target_m=z_now + h1,
                           note=f"step 4: move up h1 = {h1 / _MM:.3f} mm (fz = {fz:.1f} N)",
                           events=(Event.MOVE_UP,))
        self.state = "searching"
        return Command(table="start", note=f"step 5: start table (fz = {fz:.1f} N)",
                       events=(Event.START_TABLE,))

    def on_sample(self, obs: Observation) -> Command | None:
        p = self.p
        s = self.state
        if s == "start":  # Step 1
            self.state = "descending"
            return Command(z_target_m=-p.h_t_m, note="step 1: move down to h_t",
                           events=(Event.DESCEND,))
        if s == "descending":
            if not obs.z_done:
                return None
            self.state = "settle1"
            return None
        if s == "settle1":  # Step 2 on the first sample after the move
            if self._zero(obs):
                self.state = "done"
                return Command(insert=True, note="step 2: zero force at first contact -> step 10",
                               events=(Event.FIRST_CONTACT, Event.ZERO_AT_CONTACT,
                                       Event.INSERT))
            cmd = self._step3(obs, obs.z_m)
            return Command(cmd.z_target_m, cmd.table, False,
                           f"first contact fz = {obs.wrench[2]:.1f} N; " + cmd.note,
                           (Event.FIRST_CONTACT, *cmd.events))
        if s == "lifting":
            if obs.z_done:
                self.state = "searching"
                return Command(table="start",
                               note=f"step 5: start table (fz = {obs.wrench[2]:.1f} N)",
                               events=(Event.START_TABLE,))
            return None
        if s == "searching":  # Step 6
            if self._zero(obs):
                self.state = "stopping"
                return Command(table="stop", note="step 7: zero force -> stop table",
                               events=(Event.STOP_TABLE,))
            return None
        if s == "stopping":
            if obs.table_moving:
                return None
            if not p.verify_h2:
                self.state = "done"
                return Command(insert=True, note="step 10 (no h2 check)",
                               events=(Event.INSERT,))
            self.state = "verifying"
            return Command(z_target_m=obs.z_m - p.h2_m,
                           note=f"step 8: move down h2 = {p.h2_m / _MM:.3f} mm",
                           events=(Event.VERIFY_DOWN,))
        if s == "verifying":
            if not obs.z_done:
                return None
            self.state = "settle9"
            return None
        if s == "settle9":  # Step 9
            if self._zero(obs):
                self.state = "done"
                return Command(insert=True, note="step 9: zero force -> step 10",
                               events=(Event.VERIFIED, Event.INSERT))
            if p.step9_return == "stop_height":
                self.state = "returning"
                return Command(z_target_m=obs.z_m + p.h2_m,
                               note=f"step 9: false detection (fz = {obs.wrench[2]:.1f} N); "
                                    f"back up h2 to the stop height",
                               events=(Event.FALSE_DETECTION,))
            cmd = self._step3(obs, obs.z_m)
            return Command(cmd.z_target_m, cmd.table, False,
                           f"step 9: false detection (fz = {obs.wrench[2]:.1f} N); " + cmd.note,
                           (Event.FALSE_DETECTION, *cmd.events))
        if s == "returning":  # stop_height reading: at the stop height again -> Step 3
            if not obs.z_done:
                return None
            cmd = self._step3(obs, obs.z_m)
            return Command(cmd.z_target_m, cmd.table, False, "step 3 at the stop height; "
                           + cmd.note, cmd.events)
        return None
