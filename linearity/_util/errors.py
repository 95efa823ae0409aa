"""Errors a user can fix.  The CLI prints their message on one line and exits with status 2."""
from __future__ import annotations


class UserError(ValueError):
    """Bad input or an impossible request; the message names the problem and the fix."""


class RegionError(UserError):
    """A Linearity-Index region is empty, inverted or of the wrong size."""


class InfeasibleDesignError(UserError):
    """A design specification admits no solution; the message says which constraint blocks."""
