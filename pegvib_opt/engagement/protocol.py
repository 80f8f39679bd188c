"""Where the controller and the bench meet (paper Fig 4.4 against Figs 4.1–4.3).

A controller sees only :class:`Observation` objects (one per sensor sample) and
answers with a :class:`Command` or ``None``. What happened is carried by the command
as :class:`Event` members, never parsed back from the ``note`` text (the note is
for people: it goes to the event log and the figures' captions).

The strategy (:mod:`.strategy`) imports only this module; the simulator
(:mod:`.bench`) imports it too. Nothing here knows about either.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple, Protocol

import numpy as np

__all__ = ["Event", "Observation", "Command", "Controller", "TrialEvent"]


class Event(str, Enum):
    """What a command (or the bench) reports. Values are stable short names."""

    DESCEND = "descend"                  # Step 1: move down to h_t
    FIRST_CONTACT = "first_contact"      # the first force reading after Step 1
    ZERO_AT_CONTACT = "zero_at_contact"  # Step 2: zero force at first contact
    MOVE_UP = "move_up"                  # Step 4: move up h1 (Eq 4.3)
    START_TABLE = "start_table"          # Step 5: start/resume the sweep
    STOP_TABLE = "stop_table"            # Step 7: zero force -> stop the table
    VERIFY_DOWN = "verify_down"          # Step 8: move down h2 (Fig 4.5)
    FALSE_DETECTION = "false_detection"  # Step 9: force again -> back to Step 3
    VERIFIED = "verified"                # Step 9: zero force -> Step 10
    INSERT = "insert"                    # Step 10: commit (the controller's request)
    # bench events (not sent by controllers)
    OUTCOME = "outcome"                  # the bench's verdict at the commit
    SHUTDOWN = "shutdown"                # robot force limit held too long
    DEPTH_LIMIT = "depth_limit"          # robot refuses to go deeper than its limit
    TIMEOUT = "timeout"
    CONTACT_UNCONVERGED = "contact_unconverged"  # a physics step's solve missed its tolerance


@dataclass(frozen=True)
class Observation:
    """What the controller sees at each sensor sample.

    ``wrench`` (fx, fy, fz, mx, my, mz) in N and N·m on the peg (noisy);
    ``z_m`` the robot's commanded tip height; ``z_done`` whether the last z move is
    complete; ``table_moving`` the table controller's status.
    """

    t_s: float
    wrench: np.ndarray
    z_m: float
    z_done: bool
    table_moving: bool


@dataclass(frozen=True)
class Command:
    """Controller output for one sample (all optional). ``z_target_m`` a new robot
    height (m); ``table`` "start" or "stop"; ``insert`` commit to Step 10;
    ``note`` a label for the event log (e.g. "step 4: move up"); ``events`` what
    the command reports (:class:`Event`), which is what the bench counts."""

    z_target_m: float | None = None
    table: str | None = None
    insert: bool = False
    note: str = ""
    events: tuple[Event, ...] = ()


class Controller(Protocol):
    def on_sample(self, obs: Observation) -> Command | None: ...


class TrialEvent(NamedTuple):
    """One entry of a trial's event log: time (s), the events, the note."""

    t_s: float
    events: tuple[Event, ...]
    note: str
