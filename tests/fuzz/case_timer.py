"""One hard time limit per fuzz case: SIGALRM interrupts a hang (hypothesis's own deadline only
judges a case that has ended)."""

import signal
from contextlib import contextmanager

CASE_S = 2.0
"""Longest a single fuzz case may run [s] (issue 14: no hang over 2 s)."""


@contextmanager
def bounded(what: str, seconds: float = CASE_S):
    """Raise TimeoutError in the case if `what` runs longer than `seconds` [s]."""
    def hung(signum, frame):
        raise TimeoutError(f"{what} took longer than {seconds:g} s")
    previous = signal.signal(signal.SIGALRM, hung)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
