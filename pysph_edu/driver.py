"""The run driver: one loop for every problem, around the problem's own step.

A case's problem (:mod:`pysph_edu.problems`) starts a run
(:class:`pysph_edu.problems.base.Run`) that knows one pass of the flowchart
(Fig. 8). The driver owns what every run shares: the run folder, checkpoint and
resume, the last good state, snapshots (step 12), histories, stage timings, the
summary and the final files.
"""

from __future__ import annotations

import json
import math
import signal
import time
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from ._fortran import STAGE_ORDER, FortranError, called, known_routine, recorded, recording
from .case import MOST_STEPS, Case, CaseError, enabled, old_spelling
from .case_files import case_file_path
from .errors import BlowUp, Interrupted, LateInterrupt, RunFolderError
from .output import (
    SnapshotWriter,
    add_to_manifest,
    check_run_names,
    frame_arrays,
    frames_from,
    package_version,
    prepare_run_folder,
    provenance,
    run_files,
    write_json,
    write_npz,
)
from .paths import lock_folder, shown
from .problems.base import Run, verdict
from .progress import Progress, StageClock, deferred_interrupt, say
from .reading import MOST_ARRAY_BYTES, NpzReader


def problem_for(case: Case) -> Run:
    """The run that steps ``case``, from its problem (steps 1 and 2 of the flowchart)."""
    return case.problem.start(case)


class Loop:
    """The state of one run that is not the problem's: histories, frames, snapshot times."""

    def __init__(self, problem: Run, out: Path | None) -> None:
        self.problem, self.out = problem, out
        self.history: dict[str, list[float]] = {}
        self.frames: list[dict[str, Any]] = []
        self.frame_times = sorted(t for t in getattr(problem.case.output, "figure_times", ())
                                  if t <= problem.t_stop + 1e-12)
        self.output_times: list[float] = []
        self.writer = SnapshotWriter(out / "snapshots", problem.case.output.format) \
            if out is not None and problem.case.routines.output else None
        self.good = {k: a.copy() for k, a in problem.carried().items()}
        self.good_step = 0
        self.checks = 0  # step 13's blow-up checks made (routines.accuracy)

    def record(self) -> None:
        for key, value in self.problem.history_row().items():
            self.history.setdefault(key, []).append(value)

    def output(self, last: bool = False) -> None:
        """Step 12: a frame for the figures and a snapshot, when due (and the state a run
        ends with, ``last``)."""
        p = self.problem
        if self.frame_times and p.t >= self.frame_times[0] - (1e-9 if last else 1e-12):
            self.frames.append(p.frame())
            self.frame_times.pop(0)
        due = p.output_due() if not last else \
            (not self.output_times or self.output_times[-1] < p.t - 1e-12)
        if self.writer is not None and due:
            self.writer.write(p.t, **p.snapshot())
            self.output_times.append(p.t)

    def check(self) -> None:
        """Step 13: raise BlowUp if the fields went bad; keep the state as the last good one
        if they did not."""
        self.problem.check()
        self.checks += 1
        for key, array in self.problem.carried().items():
            np.copyto(self.good[key], array)
        self.good_step = self.problem.step

    def write_last_good(self) -> None:
        """The state of the last check that passed, for a run that blew up."""
        if self.out is not None:
            write_npz(self.out / "last_good.npz", step=self.good_step, **self.good,
                      kind=self.problem.kind)

    def save_checkpoint(self, path: Path) -> None:
        """Everything the loop carries from one step to the next, to resume bit for bit."""
        p = self.problem
        meta = {"version": package_version(), "problem": p.case.case.problem,
                "case": p.case.as_dict(), "scalars": p.scalars(), "routines": recorded(),
                "frame_times": self.frame_times, "output_times": self.output_times,
                "checks": self.checks}
        # arrays whose size the run's state decides (a kept pair list), beside the carried
        kept = p.kept_arrays() if hasattr(p, "kept_arrays") else {}
        write_npz(path, **p.carried(), **kept, **{f"history_{k}": np.array(v)
                                                  for k, v in self.history.items()},
                  **frame_arrays(self.frames), meta=json.dumps(meta))

    def resume(self, path: Path) -> dict[str, str]:
        """Continue from a checkpoint written by :meth:`save_checkpoint` for the same case;
        the record of the routines called before it. Every array's header (shape, type) is
        checked against what this run holds before its data is read, and only the arrays
        the run needs are read: a forged file costs no memory or time before its refusal."""
        p = self.problem
        if not path.is_file():
            raise CaseError(f"{path}: no checkpoint to resume from (a run writes one when it "
                            "is interrupted)")
        carried = p.carried()
        most = max(MOST_ARRAY_BYTES, 8 * sum(a.nbytes for a in carried.values()))
        try:
            with NpzReader(path, most) as data:
                meta = _meta(path, data)
                _refuse_foreign(path, meta, p.case)
                _check_meta(path, meta, p)
                for key, array in carried.items():
                    np.copyto(array, data.read(key, shape=array.shape, kind=array.dtype.kind))
                if hasattr(p, "restore_kept"):  # their sizes from the carried just read
                    p.restore_kept(data.read)
                self.history = _checked_history(path, data, p, meta["scalars"]["step"])
                self.frames = _checked_frames(path, data, p, len(p.kind))
            p.restore(meta["scalars"])
        except CaseError:
            raise
        except RunFolderError as err:  # a header that does not fit, a damaged member
            raise CaseError(f"not a checkpoint this run can resume: {err}") from None
        except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as err:
            raise CaseError(f"{path}: not a checkpoint this version can resume: damaged, "
                            f"truncated or not one at all ({type(err).__name__})") from None
        self.frame_times, self.output_times = meta["frame_times"], meta["output_times"]
        self.checks = meta["checks"]
        _refuse_bad_start(p.check, f"{path}: the checkpoint's state")  # every problem's
        for key, array in carried.items():  # the last good state is the resumed one
            np.copyto(self.good[key], array)
        self.good_step = p.step
        if self.writer is not None:
            self.writer.resume(self.output_times)
        return dict(meta["routines"])


def _meta(path: Path, data: NpzReader) -> dict[str, Any]:
    """A checkpoint's meta data: one JSON text (at most a few MB), read as a table."""
    if "meta" not in data:
        raise CaseError(f"{path}: not a checkpoint this version can resume: no meta data")
    text = data.read("meta", shape=(), kind="U")
    if text.dtype.itemsize > MOST_META_BYTES:
        raise CaseError(f"{path}: not a checkpoint this run can resume: its meta data is "
                        f"{text.dtype.itemsize >> 20} MiB")
    try:
        meta = json.loads(str(text))
    except RecursionError:
        raise CaseError(f"{path}: not a checkpoint this run can resume: its meta data is "
                        "nested too deeply") from None
    if not isinstance(meta, dict):
        raise CaseError(f"{path}: not a checkpoint this run can resume: its meta data is not "
                        "a table")
    return meta


MOST_META_BYTES = 16 << 20
"""The largest meta data a checkpoint may hold (its JSON as UTF-32 text: 16 MiB)."""


def _checked_frames(path: Path, data: NpzReader, p: Run, n: int) -> list[dict[str, Any]]:
    """The frames of Fig. 14 in a checkpoint: no more than the case's figure times, each
    array no longer than the run's particles (from the headers), then read."""
    if "n_frames" not in data:
        return []
    count = int(data.read("n_frames", shape=(), kind="iu"))
    most = len(getattr(p.case.output, "figure_times", ()))
    if not 0 <= count <= most:
        raise CaseError(f"{path}: {count} frames, more than the case's {most} figure_times")
    for key in data.files:
        if key.startswith("frame") and key != "n_frames" and (
                len(data.shape(key)) > 2 or (data.shape(key) and data.shape(key)[0] > n)):
            raise CaseError(f"{path}: the frame array {key!r} is {data.shape(key)}: not a "
                            "frame of this run")
    return frames_from(data)


def _number(value: Any, whole: bool = False) -> bool:
    """A JSON number of the checkpoint (not a bool); a whole one with ``whole``."""
    if isinstance(value, bool):
        return False
    return isinstance(value, int) if whole else isinstance(value, (int, float))


def _check_meta(path: Path, meta: Any, p: Run) -> None:
    """A checkpoint's scalars against the schema of this problem: the same names as
    ``p.scalars()`` with values of the same kind, a time within the run, output and frame
    times that this case can have. Anything else is refused in one line."""
    def refuse(what: str) -> None:
        raise CaseError(f"{path}: not a checkpoint this run can resume: {what}")

    if not isinstance(meta, dict):
        refuse("its meta data is not a table")
    fresh, scalars = p.scalars(), meta.get("scalars")
    if not isinstance(scalars, dict) or set(scalars) != set(fresh):
        refuse(f"scalars must name exactly {sorted(fresh)}")
    for key, value in fresh.items():
        got = scalars[key]
        if isinstance(value, dict):
            ok = isinstance(got, dict) and set(map(str, value)) == set(got) and \
                all(_number(v, True) and v >= 0 for v in got.values())
        elif isinstance(value, list):
            ok = isinstance(got, list) and len(got) == len(value) and \
                all(_number(v) for v in got)
        else:
            ok = _number(got, whole=isinstance(value, int)) and not (
                isinstance(got, float) and got != got)
        if not ok:
            refuse(f"scalars.{key} = {got!r}")
    step, t_stop = scalars["step"], p.t_stop
    t = scalars.get("t", step * getattr(p.case.numerics, "dt", 0.0))
    if not (0 <= step <= MOST_STEPS and 0.0 <= t <= t_stop * (1 + 1e-12)):
        refuse(f"step {step!r} at t = {t!r} s is not within this run (0 to {t_stop:g} s)")
    if "next_output" in scalars:
        interval = p.case.output.interval
        if not 0.0 <= scalars["next_output"] <= t + interval * (1 + 1e-9) + 1e-12:
            refuse(f"scalars.next_output = {scalars['next_output']!r} with t = {t!r} and "
                   f"output.interval = {interval!r}")
    times = {k: meta.get(k) for k in ("frame_times", "output_times")}
    for key, value in times.items():
        if not isinstance(value, list) or not all(_number(v) and v == v for v in value) or \
                value != sorted(value):
            refuse(f"{key} must be a sorted list of times")
    figure_times = set(getattr(p.case.output, "figure_times", ()))
    if not set(times["frame_times"]) <= figure_times:
        refuse("frame_times are not among the case's figure_times")
    if any(v > t + 1e-9 or v < 0 for v in times["output_times"]) or \
            len(times["output_times"]) > step + 2:
        refuse("output_times are not times of this run before the checkpoint")
    if not _number(meta.get("checks"), True) or not 0 <= meta["checks"] <= step + 1:
        refuse(f"checks = {meta.get('checks')!r}")
    routines = meta.get("routines")
    if not isinstance(routines, dict) or not all(
            isinstance(k, str) and known_routine(k) and v in ("", *STAGE_ORDER)
            for k, v in routines.items()):
        refuse("routines must name the routines called so far (routines of pysph-edu), each "
               "with its stage")


def _checked_history(path: Path, data: NpzReader, p: Run,
                     step: int) -> dict[str, list[float]]:
    """The histories of a checkpoint: this problem's names, one-dimensional, equally long and
    no longer than the records of ``step`` steps (from the headers), then read."""
    keys = [k for k in data.files if k.startswith("history_")]
    names = set(p.history_row())
    shapes = {data.shape(k) for k in keys}
    most = step // max(p.record_every, 1) + 3  # a row per record, t = 0 and the end
    unknown = sorted({k[len("history_"):] for k in keys} - names)
    if unknown:
        raise CaseError(f"{path}: not a checkpoint this run can resume: a history "
                        f"{shown(unknown[0])!r} that this problem does not keep")
    if len(shapes) > 1 or any(len(s) != 1 or s[0] > most for s in shapes):
        raise CaseError(f"{path}: not a checkpoint this run can resume: its histories are "
                        f"{sorted(shapes)[:3]}, not one value per record of its {step} steps "
                        f"(at most {most}), all of one length")
    return {k[len("history_"):]: data.read(k, kind="fiub").tolist() for k in keys}


def _refuse_foreign(path: Path, meta: dict[str, Any], case: Case) -> None:
    """One line for a checkpoint of another version, problem, case or --set values."""
    version = meta.get("version")
    if version != package_version():
        raise CaseError(f"{path}: written by pysph-edu {version or 'before 0.1'}, this is "
                        f"{package_version()}: start the run again")
    if meta.get("problem") != case.case.problem:
        raise CaseError(f"{path}: a checkpoint of a {meta.get('problem')} run, not of "
                        f"{case.case.problem}")
    if meta.get("case") != json.loads(json.dumps(case.as_dict())):
        raise CaseError(f"{path}: the checkpoint was written by a different case or different "
                        "--set values; resume with the same ones")


CHECKPOINT_EVERY = 300.0
"""Seconds of wall time between two checkpoints of a long run (``--checkpoint-every``)."""


def run(case: Case, out_dir: str | Path | None = None, progress: bool = False,
        resume: bool = False, overwrite: bool = False,
        stop: Callable[[], bool] | None = None,
        checkpoint_every: float = CHECKPOINT_EVERY) -> Any:
    """Run a case (the plate, a tank or the dam break) and return its result.

    The result has ``summary`` (the figures of ``summary.json``) and the final
    fields. With ``out_dir``, snapshots, ``final.npz``, ``frames.npz`` and
    ``summary.json`` are written there; a new run refuses a non-empty folder
    unless ``overwrite``, which removes the files of the earlier run there (and
    nothing else) first. The run holds ``out_dir/run.lock`` while it writes: a
    second run into the same folder is refused. Every ``checkpoint_every``
    seconds of wall time (and when it is interrupted: Ctrl-C, SIGTERM, SIGHUP, or
    ``stop()`` turning true) the run writes ``out_dir/checkpoint.npz``; with
    ``resume`` it continues from there and ends exactly as an uninterrupted run
    would.

    Raises
    ------
    BlowUp
        A fluid run produced a non-finite value, a particle outside the domain,
        a density far from rho0 or a collapsing time step; the last good state
        is written first to ``out_dir/last_good.npz``.
    CaseError
        Among others: the starting state already fails step 13's checks.
    """
    wall_start = time.perf_counter()
    out = Path(out_dir) if out_dir is not None else None
    if resume and out is None:
        raise CaseError("resume needs the folder of the interrupted run")
    if not checkpoint_every >= 0:
        raise CaseError(f"checkpoint_every = {checkpoint_every!r}: give seconds >= 0 (0: only "
                        "when interrupted)")
    notes: list[str] = []
    with _held(out, notes), recording() as calls:  # calls: the record of what the run calls
        for note in notes:
            say(note)
        return _run(case, out, progress, resume, overwrite, stop, checkpoint_every, wall_start,
                    calls)


Case.run = old_spelling(run, "case.run(...)", "pysph_edu.run(case, ...)")  # README's API before 0.1


def run_or_stop(case: Case, **options: Any) -> Any:
    """:func:`run`, for a command of several runs: a run that a signal interrupted stops the
    whole command (:class:`Interrupted`), after it wrote its checkpoint."""
    result = run(case, **options)
    if result.summary["stopped_by"] == "interrupted":
        raise Interrupted(int(getattr(signal, result.summary["interrupted_by"])))
    return result


@contextmanager
def _held(out: Path | None, notes: list[str]) -> Iterator[None]:
    """The run folder's lock while the run writes there (nothing without a folder)."""
    if out is None:
        yield
        return
    if out.exists() and not out.is_dir():
        raise RunFolderError(f"{out}: exists and is not a folder; give another --out")
    with lock_folder(out, notes):
        yield


def _run(case: Case, out: Path | None, progress: bool, resume: bool, overwrite: bool,
         stop: Callable[[], bool] | None, checkpoint_every: float, wall_start: float,
         calls: dict[str, str]) -> Any:
    # Ctrl-C, SIGTERM or SIGHUP from here on stop the loop between two steps and the run is
    # written as it stands; after the loop they wait until every file is on disk
    with deferred_interrupt() as signalled:
        def interrupted() -> int:
            return signalled() or (int(signal.SIGINT) if stop is not None and stop() else 0)

        if out is not None and not resume:
            prepare_run_folder(out, overwrite)  # a new run never mixes with an earlier one
        elif out is not None:
            check_run_names(out)  # a resumed run follows no symbolic link either
        problem = problem_for(case)
        loop = Loop(problem, out)
        if resume:
            calls.update(loop.resume(out / "checkpoint.npz"))  # what ran before the cut
        else:
            problem.start()
            _first_output(loop)
        first_step = problem.step
        stopped_by, loop_time, clock = _time_loop(loop, progress, interrupted, checkpoint_every)
        summary = _finish(loop, stopped_by, loop_time, first_step, clock, resume)
        judge = getattr(case.problem, "verdict", None)  # beyond the protocol: optional
        summary.update(judge(case, summary) if judge is not None else verdict(
            "-", None, math.nan, "the problem states no reference to be within"))
        if stopped_by == "interrupted":
            summary["interrupted_by"] = signal.Signals(interrupted() or signal.SIGINT).name
        summary["routines_called"] = called(calls)
        summary["wall_time_s"] = time.perf_counter() - wall_start
        if out is not None:
            write_json(out / "summary.json", summary)
            if stopped_by != "interrupted" and (out / "checkpoint.npz").exists():
                (out / "checkpoint.npz").unlink()  # the run is complete: nothing to resume
            add_to_manifest(out, run_files(out))
        late = signalled() if stopped_by != "interrupted" else 0
    if late:  # Ctrl-C after the loop: the run is complete and written; now it stops
        raise LateInterrupt(late)
    hist = {k: np.array(v) for k, v in loop.history.items()}
    return problem.result(summary, hist, loop.frames, out)


def _first_output(loop: Loop) -> None:
    """The state at t = 0: the first history row, the first check and snapshot. A starting
    state that already fails the checks is bad input, not a blow-up: no step was taken."""
    p = loop.problem
    if p.record_at_ends:
        loop.record()
    if p.check_every:
        _refuse_bad_start(loop.check, f"{p.case.source}: the starting state, before any step,")
    loop.output()


def _refuse_bad_start(check: Callable[[], None], what: str) -> None:
    """A state a run would start from (t = 0, or a checkpoint) that fails step 13's checks
    is bad input, not a blow-up: no step was taken."""
    try:
        check()
    except BlowUp as err:
        raise CaseError(f"{what} fails step 13's checks: {err}") from None


def checkpoint_after(case: Case, folder: Path, steps: int) -> Path:
    """Call the problem's ``advance`` ``steps`` times (one step, or the steps to the next
    record for a loop that runs in Fortran) and write the checkpoint an interrupted run would
    leave in ``folder`` (to look inside one, or to test what resume accepts)."""
    with recording():  # an interrupted run's checkpoint carries the record of what ran
        problem = problem_for(case)
        loop = Loop(problem, folder)
        problem.start()
        _first_output(loop)
        clock = StageClock()
        for _ in range(steps):
            problem.advance(clock)
            loop.output()
        loop.save_checkpoint(folder / "checkpoint.npz")
    return folder / "checkpoint.npz"


def _time_loop(loop: Loop, progress: bool, interrupted: Callable[[], int],
               checkpoint_every: float = 0.0) -> tuple[str, float, StageClock]:
    """Steps the problem to its end: its step (the flowchart), 12 output, 13 accuracy.
    Every ``checkpoint_every`` seconds of wall time (0: never) the state is checkpointed
    between two steps, where an interrupted run writes it too. Returns why it stopped,
    the loop's wall time and the stages' times."""
    p, out = loop.problem, loop.out
    bar, clock, stopped_by = Progress(p.t_stop, enabled=progress), StageClock(), p.stopped_by
    start = last_checkpoint = time.perf_counter()
    while not p.done():
        if interrupted():  # Ctrl-C, SIGTERM or SIGHUP: stop between two steps, consistent
            stopped_by = "interrupted"
            if out is not None:
                loop.save_checkpoint(out / "checkpoint.npz")
            break
        if out is not None and checkpoint_every > 0 and \
                time.perf_counter() - last_checkpoint >= checkpoint_every:
            loop.save_checkpoint(out / "checkpoint.npz")  # atomic: the old one until then
            last_checkpoint = time.perf_counter()
        with _last_good_on_blow_up(loop):
            p.advance(clock)                                # the flowchart, steps 2 to 11
            loop.output()                                   # 12 output
            clock.lap("output")
            if p.check_every and p.step % p.check_every == 0:
                loop.check()                                # 13 accuracy
            clock.lap("accuracy")
        if p.step % p.record_every == 0:
            loop.record()
            note, fraction = p.progress()
            bar.update(p.step, p.t, note, fraction=fraction)
        clock.lap("output")
    if stopped_by != "interrupted":
        stopped_by = p.stopped_by
        p.finish()
        if p.check_every:
            with _last_good_on_blow_up(loop):
                p.check()  # 13 on the state the run ends with: no late blow-up
        loop.output(last=True)  # the series ends with the state the run ends with
    if p.record_at_ends:
        loop.record()
    bar.close()
    return stopped_by, time.perf_counter() - start, clock


@contextmanager
def _last_good_on_blow_up(loop: Loop) -> Iterator[None]:
    """A blow-up leaves the last good state on disk. A Fortran status or an array that
    f2py refuses is looked at first: if the fields went bad, that is the blow-up to say."""
    try:
        yield
    except BlowUp:
        loop.write_last_good()
        raise
    except (FortranError, ValueError):
        try:
            loop.problem.check()
        except BlowUp:
            loop.write_last_good()
            raise
        raise


def _finish(loop: Loop, stopped_by: str, loop_time: float, first_step: int,
            clock: StageClock, resumed: bool) -> dict[str, Any]:
    """The final files (the state first: nothing after the loop can lose the run) and the
    summary with the comparison against the reference."""
    p, out = loop.problem, loop.out
    hist = {k: np.array(v) for k, v in loop.history.items()}
    final = p.final_arrays(hist)
    if out is not None:
        write_npz(out / "final.npz", **final)
    figures, compared = p.compare(hist)
    if out is not None and compared:
        write_npz(out / "final.npz", **final, **compared)
    if out is not None and loop.frames:
        write_npz(out / "frames.npz", **frame_arrays(loop.frames))
    steps_run = p.step - first_step
    case = p.case
    return {
        "case": case.name, "problem": case.case.problem, "case_file": case_file_path(case),
        **p.summary(loop_time, steps_run),
        "steps": p.step, "t_end": p.t, "stopped_by": stopped_by,
        "wall_time_s": 0.0, "loop_time_s": loop_time,
        "stage_time_s": clock.seconds,
        "stage_us_per_step": {k: 1e6 * v / max(steps_run, 1) for k, v in clock.seconds.items()},
        "resumed_at_step": first_step if resumed else None,
        "snapshots_written": len(loop.output_times), "accuracy_checks": loop.checks,
        "routines": enabled(case.routines),
        **figures,
        **provenance(),
        "resolved_case": case.as_dict(),
    }
