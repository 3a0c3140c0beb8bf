"""SIGTERM as an exception, so that ``finally`` blocks clean up as on Ctrl-C.

Python turns SIGINT into :class:`KeyboardInterrupt` but lets SIGTERM end the process at
once: worker processes, temporary files and locks would be left behind.
:func:`sigterm_raises` makes SIGTERM raise :class:`Terminated` (a ``KeyboardInterrupt``,
so code that cleans up on Ctrl-C cleans up on SIGTERM too).
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["Terminated", "sigterm_raises"]


class Terminated(KeyboardInterrupt):
    """SIGTERM was received."""


@contextmanager
def sigterm_raises() -> Iterator[None]:
    """Raise :class:`Terminated` on SIGTERM inside the block (main thread only).

    A second SIGTERM while the first one's clean-up runs is ignored, so the clean-up is
    not cut short. Outside the main thread signals cannot be handled and are left alone.
    """

    def handler(signum: int, frame: FrameType | None) -> None:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise Terminated

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
