"""The errors of bag I/O: every one an :class:`~thrust_estimator.core.errors.InputError`."""

from __future__ import annotations

from thrust_estimator.core.errors import InputError

__all__ = ["BagError", "JointNotInMessageError", "MalformedMessageError"]


class BagError(InputError):
    """A bag cannot be opened, read or written (the message names the path and the reason)."""


class MalformedMessageError(InputError):
    """A CDR message cannot be decoded; ``str(err)`` is the short reason (``"truncated message"``, ...).

    A :class:`ValueError` (through InputError), so ``except ValueError`` catches it.
    """


class JointNotInMessageError(MalformedMessageError):
    """A JointState whose non-empty ``name`` does not hold the joint asked for (another driver's message).

    A :class:`MalformedMessageError` to readers of a bag (``joint 'x' not in name``); a node tells it
    apart by its type, not by its text.
    """
