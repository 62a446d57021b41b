"""The ``pysph-edu`` command's entry point: light, so that Ctrl-C while numpy, matplotlib
and the compiled core load is answered in one line (exit status 130), not a traceback.

Its first statements note SIGINT, SIGTERM and SIGHUP instead of raising, until the command
line is loaded (nothing can escape while numpy and the rest load, nor be turned into another
error by a class being made); :func:`main` then answers a noted one at once, or lets each
raise :class:`pysph_edu.errors.Signalled` (a KeyboardInterrupt that knows its signal) wherever
no run defers it: a run checkpoints, other work stops with a line and the signal's exit status
(130, 143, 129), never silently."""

import _signal  # the C module, loaded at once (``signal`` first builds its enums: milliseconds)

_NOTED: list = []


def _note(signum: int, frame: object) -> None:
    _NOTED.append(signum)


CAUGHT = tuple(getattr(_signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(_signal, n))
for _signum in CAUGHT:  # from here on no signal raises while the command loads
    _signal.signal(_signum, _note)

import os  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402

# numpy's BLAS would start a thread per core that waits, spinning, for work it hardly ever
# gets here (a few small products per record), and takes a core from the Fortran's OpenMP
# threads while it spins: one thread, unless the user asks for more
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

EXIT = {1: 129, 2: 130, 15: 143}


def _stopped(signum: int) -> int:
    name = signal.Signals(signum).name
    print("pysph-edu: interrupted" + ("" if signum == signal.SIGINT else f" ({name})"),
          file=sys.stderr)
    return EXIT.get(signum, 130)


def main(argv: object = None) -> int:
    """Load the command line, then run it."""
    from .cli import main as cli_main  # the signals are still only noted while it loads
    from .progress import raise_on_signals

    if _NOTED:
        return _stopped(_NOTED[0])
    raise_on_signals()  # from now on a signal raises Signalled, where no run defers it
    try:
        code = cli_main(argv)
    except KeyboardInterrupt as err:  # a signal while the command answered another
        code = _stopped(getattr(err, "signum", int(signal.SIGINT)))
    for signum in CAUGHT:  # the answer is given: a signal while Python shuts down changes it
        signal.signal(signum, signal.SIG_IGN)  # no more
    return code
