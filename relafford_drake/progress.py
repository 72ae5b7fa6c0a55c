"""One-line notes for people about slow first-time work: model loading and the on-disk caches.

Library code calls :func:`note`, which logs at INFO on the ``relafford_drake.progress`` logger,
so a library user sees the notes only when they turn logging on. The command line shows them
on stderr (:func:`show_on_stderr`) when a person is watching: a terminal, and neither
``--json`` nor ``--quiet``; piped or captured, stderr stays the one-line error contract.
"""

from __future__ import annotations

import logging
import sys

_LOG = logging.getLogger("relafford_drake.progress")


def note(message: str, *args) -> None:
    """Say what slow work starts now (``message % args``), e.g. a model loading."""
    _LOG.info(message, *args)


def show_on_stderr(stream=None) -> None:
    """Print the notes on ``stream`` (stderr) as ``relafford: ...`` lines."""
    if any(getattr(h, "_relafford", False) for h in _LOG.handlers):
        return
    handler = logging.StreamHandler(stream or sys.stderr)
    handler.setFormatter(logging.Formatter("relafford: %(message)s"))
    handler._relafford = True
    _LOG.addHandler(handler)
    _LOG.setLevel(logging.INFO)
    _LOG.propagate = False
