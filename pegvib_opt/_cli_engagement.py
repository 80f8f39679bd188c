"""CLI subcommands for the engagement part of pegvib_opt (registered by :mod:`pegvib_opt.cli`)."""

from __future__ import annotations


def register(sub) -> None:
    """Add this area's subcommands to the pegvib-opt parser."""
