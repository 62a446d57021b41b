"""Shared helpers for the tests (run against the installed package)."""

from __future__ import annotations

import os

# make test runs two processes (pytest-xdist) on a machine that may have two cores: one
# OpenMP thread each, unless asked (a test of the threads starts its own processes)
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20161106)


def lattice(n: int, dx: float = 1.0) -> np.ndarray:
    """An n x n square lattice of spacing dx, as (n*n, 2)."""
    g = np.arange(n) * dx
    xx, yy = np.meshgrid(g, g, indexing="xy")
    return np.column_stack([xx.ravel(), yy.ravel()])


# ---------------------------------------------------------------- a line of progress a minute

class _Heartbeat:
    """Prints a line every :data:`EVERY` seconds (tests done, the one running), so that
    `make test` shows progress at least that often, in a terminal and in a CI log alike."""

    EVERY = 45.0

    def __init__(self) -> None:
        import threading

        self.current, self.done = "", 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._beat, daemon=True)

    def _beat(self) -> None:
        import sys
        import time

        start = time.monotonic()
        while not self.stop.wait(self.EVERY):
            print(f"\n[{time.monotonic() - start:.0f} s: {self.done} tests done, running "
                  f"{self.current}]", file=sys.__stderr__, flush=True)


_HEART = _Heartbeat()


def pytest_sessionstart(session: pytest.Session) -> None:
    _HEART.thread.start()


def pytest_runtest_logstart(nodeid: str, location: tuple) -> None:
    _HEART.current = nodeid


def pytest_runtest_logfinish(nodeid: str, location: tuple) -> None:
    _HEART.done += 1


def pytest_sessionfinish(session: pytest.Session) -> None:
    _HEART.stop.set()
