"""Shared helpers for the tests (run against the installed package)."""

from __future__ import annotations

import os
from collections.abc import Iterator

# make test runs two processes (pytest-xdist) on a machine that may have two cores: one
# OpenMP thread each, unless asked (a test of the threads starts its own processes)
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20161106)


@pytest.fixture(autouse=True, scope="session")
def _outside_the_checkout(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Every test, and every command it starts, runs in a temporary folder: nothing is
    written into the checkout, and ``python -m pysph_edu`` finds the installed package (the
    checkout's ``pysph_edu/`` has no compiled core), never the sources beside it."""
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))
    try:
        yield
    finally:
        os.chdir(here)


# ---------------------------------------------------------------- a line of progress a minute

class _Heartbeat:
    """Prints a line every :data:`EVERY` seconds (tests done, the one running), so that
    `make test` shows progress at least that often, in a terminal and in a CI log alike."""

    EVERY = 45.0

    def __init__(self) -> None:
        import threading

        self.current, self.done, self.total = "", 0, 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._beat, daemon=True)

    def _beat(self) -> None:
        import sys
        import time

        start = time.monotonic()
        while not self.stop.wait(self.EVERY):
            of = f" of {self.total}" if self.total else ""
            print(f"\n[{time.monotonic() - start:.0f} s: {self.done}{of} tests done, running "
                  f"{self.current}]", file=sys.__stderr__, flush=True)


_HEART = _Heartbeat()


def pytest_sessionstart(session: pytest.Session) -> None:
    _HEART.thread.start()


def pytest_collection_finish(session: pytest.Session) -> None:
    _HEART.total = len(session.items)  # after -m's selection; with workers, theirs below


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_node_collection_finished(node: object, ids: list[str]) -> None:
    _HEART.total = len(ids)


def pytest_runtest_logstart(nodeid: str, location: tuple) -> None:
    _HEART.current = nodeid


def pytest_runtest_logfinish(nodeid: str, location: tuple) -> None:
    _HEART.done += 1


def pytest_sessionfinish(session: pytest.Session) -> None:
    _HEART.stop.set()
