"""Exceptions raised by pegvib_opt.

Every user-facing error is a :class:`ParameterError` (a ``ValueError``) whose
message names the offending parameter and its valid range, so that the CLI can
print it as one line and library users can catch it without importing solver
internals.
"""

from __future__ import annotations

__all__ = ["ParameterError", "ModelError"]


class ParameterError(ValueError):
    """An input is outside its valid range (the message names it and the range)."""


class ModelError(RuntimeError):
    """The model cannot be evaluated at this point (e.g. a singular impact system).

    The message names the cause (for example "stretched arm: theta2 = 0").
    """
