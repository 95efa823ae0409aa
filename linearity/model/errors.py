"""The model layer's messages to the user: :class:`ModelError` (a model that cannot be found,
read or used) and :class:`ModelNote` (something the loader did on the user's behalf)."""
from __future__ import annotations

from .._util.errors import UserError


class ModelError(UserError):
    """A model cannot be found, read, or used; the message names the problem and the fix."""



class ModelNote(UserWarning):
    """Something the loader did on the user's behalf (locked a mimic gripper, dropped a
    coupling); the message names the joints and the option that undoes it."""

