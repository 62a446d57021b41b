"""Reading a run back, and drawing it: ``pysph_edu.load(DIR)``, ``plot``, ``figures``.

A run folder holds everything its figures need; :func:`figures` redraws them from
the folder alone (``pysph-edu figures DIR``), the same way as for a run just made.
"""

from __future__ import annotations

import base64
import binascii
import contextlib
import re
import shlex
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import RunFolderError
from .output import VTK_NAMES, recording_files
from .paths import shown
from .problems import case_from_dict
from .reading import (
    SNAPSHOT_NAME,
    NpzReader,
    read_json,
    read_npz,
    read_text,
    regular_file,
    snapshot_files,
)

Result = Any
"""What :func:`pysph_edu.run` returns, and what a loaded run rebuilds (:attr:`Run.result`):
the result of the case's problem (``HeatResult``, ``FluidResult``, a student's own)."""


def plot(result: Result | Run) -> list[Any]:
    """The paper's figures for a run as matplotlib figures (a notebook shows them); nothing
    is written and the session's backend is left as it is."""
    result = result.result if isinstance(result, Run) else result
    return result.case.problem.figures(result, None)


def figures(result: Result | Run, out_dir: str | Path | None = None) -> list[Path]:
    """Draw the paper's figures for a run into ``out_dir`` (by default the run's folder),
    from a finished run or from a folder loaded with :func:`load`."""
    if isinstance(result, Run):
        own, result = result.folder, result.result
    else:
        own = result.out_dir
    folder = Path(out_dir) if out_dir is not None else own
    if folder is None:
        raise ValueError("figures: give out_dir (this run was not written to a folder)")
    mine = own is not None and folder.resolve() == Path(own).resolve()
    # each figure is in the run's manifest as soon as it is on disk: a run stopped between
    # two figures (a signal, kill -9) lists what it drew, and --overwrite removes it
    with recording_files(folder) if mine else contextlib.nullcontext():
        return result.case.problem.figures(result, folder)


def _rebuilt(folder: Path, summary: dict[str, Any], case_file: Path | None = None) -> Result:
    """The result of a run from its folder alone: the case from summary.json, the set-up
    rebuilt from it, the fields from final.npz, the frames of Fig. 14 from frames.npz. A
    problem in a file is loaded only from ``case_file``, named again by the user: a run
    folder is data and never makes pysph-edu import code."""
    if not isinstance(summary.get("resolved_case"), dict):
        raise RunFolderError(f"{folder / 'summary.json'}: no resolved_case table: not a run "
                             "this version can redraw")
    recorded = summary.get("case_file")
    named = shlex.quote(recorded) if isinstance(recorded, str) and recorded.isprintable() \
        else "CASE.toml"
    again = (f"pysph-edu figures {shlex.quote(str(folder))} --case {named}, or "
             f"pysph_edu.load({str(folder)!r}, case=...)")
    case = case_from_dict(summary["resolved_case"], f"{folder / 'summary.json'}", case_file,
                          again)
    final = _arrays(folder / "final.npz")
    try:
        return _from_arrays(folder, summary, case, final)
    except KeyError as err:
        raise RunFolderError(f"{folder / 'final.npz'}: the array {err} is missing: not a run "
                             "this version can redraw") from None
    except ValueError as err:  # shapes that do not fit the case
        raise RunFolderError(f"{folder / 'final.npz'}: does not fit the case of its "
                             f"summary.json ({err})") from None


def _arrays(path: Path) -> dict[str, NDArray]:
    """Every array of an npz file of the folder (a regular file, its headers checked before
    its data, within :data:`pysph_edu.reading.MOST_ARRAY_BYTES`), or a one-line error."""
    return read_npz(path)


def _from_arrays(folder: Path, summary: dict[str, Any], case: Any,
                 final: dict[str, NDArray]) -> Result:
    return case.problem.rebuild(case, summary, final, folder)


@dataclass
class Run:
    """A run folder: its summary, the times of its snapshots, and the snapshots themselves.

    ``run[i]`` is snapshot i as a dict of arrays (x, v, rho, p, temperature, kind, t);
    ``run.final`` is the final state; ``run.summary`` the figures of ``summary.json``.
    """

    folder: Path
    summary: dict[str, Any]
    files: list[Path]
    times: NDArray
    case_file: Path | None = None
    """The case file the user named again for a run of a problem in a file (the folder
    alone never makes pysph-edu import code)."""

    def __len__(self) -> int:
        return len(self.files)

    def __getitem__(self, i: int | slice) -> Any:
        """Snapshot i (a dict of arrays), or a list of them for a slice (``run[1:3]``).

        The keys are the same whatever the file: ``t``, ``x`` (n, 2), ``kind``, ``id``
        and the problem's arrays (``temperature``; or ``v`` (n, 2), ``rho``, ``p``)."""
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(len(self)))]
        path = self.files[i]
        if path.suffix == ".npz":
            return _arrays(path)
        snap = read_vtu(path)
        names = {v: k for k, v in VTK_NAMES.items()}
        out = {names.get(k, k): a for k, a in snap.items()}
        if "v" in out:
            out["v"] = out["v"][:, : out["x"].shape[1]]  # VTK vectors carry a zero z
        return out | {"t": np.array(self.times[i])}

    def __repr__(self) -> str:
        s = self.summary
        return (f"Run({str(self.folder)!r}: {s.get('case', '?')}, {len(self)} snapshots, "
                f"t = {s.get('t_end', float('nan')):.4g} s, {s.get('steps', '?')} steps)")

    def _repr_html_(self) -> str:
        keys = [k for k in ("case", "problem", "kernel", "boundary", "particles", "steps",
                            "t_end", "wall_time_s", "mean_abs_error", "max_abs_error",
                            "pressure_rms_error", "front_error_mean") if k in self.summary]
        rows = "".join(f"<tr><td>{k}</td><td>{self.summary[k]}</td></tr>" for k in keys)
        return (f"<p><b>{self.folder}</b>: {len(self)} snapshots</p>"
                f"<table>{rows}</table>")

    @property
    def result(self) -> Result:
        """The run rebuilt from the folder alone, as :func:`pysph_edu.run` returned it."""
        return _rebuilt(self.folder, self.summary, self.case_file)

    def plot(self) -> list[Any]:
        """The paper's figures for this run as matplotlib figures (see :func:`plot`)."""
        return plot(self)

    def figures(self, out_dir: str | Path | None = None) -> list[Path]:
        """Draw the paper's figures into ``out_dir`` (this folder by default)."""
        return figures(self, out_dir)

    @property
    def final(self) -> dict[str, NDArray]:
        return _arrays(self.folder / "final.npz")


def load(folder: str | Path, case: str | Path | None = None) -> Run:
    """Read a run written by ``pysph-edu run`` or ``pysph_edu.run(case, out_dir=...)``.

    Snapshots are read from their npz files, or from the .vtu files of the .pvd series when
    the run wrote VTK only: only the regular files of the folder's ``snapshots/`` named as
    a run names them, each snapshot's time read alone from its file. A run of a problem in a
    file (``file.py:Class``) is rebuilt (``.result``, the figures) only with ``case``, its
    case file named again: the folder alone never makes pysph-edu import code.
    """
    if not isinstance(folder, (str, Path)):
        raise TypeError(f"load: give the folder of a run (a str or Path, such as "
                        f"'out/my_case'), not {folder!r}")
    folder = Path(folder)
    if not (folder / "summary.json").is_file():
        raise FileNotFoundError(f"{shown(folder)}: no summary.json: not the folder of a run")
    summary = read_json(folder / "summary.json")
    if not isinstance(summary, dict):
        raise RunFolderError(f"{shown(folder / 'summary.json')}: not a table of figures")
    files, times = _snapshots(folder / "snapshots")
    return Run(folder=folder, summary=summary, files=files, times=np.array(times),
               case_file=Path(case) if case is not None else None)


def _snapshots(snaps: Path) -> tuple[list[Path], list[float]]:
    """The snapshot files of a run and their times: the npz files, else the .pvd series."""
    files = snapshot_files(snaps)
    if files:
        times = []
        for f in files:
            with NpzReader(f) as npz:
                if "t" not in npz:
                    raise RunFolderError(f"{shown(f)}: a snapshot without its time t")
                times.append(float(npz.read("t", shape=(), kind="fiu")))
        return files, times
    pvd = snaps / "series.pvd"
    if not (pvd.exists() or pvd.is_symlink()):
        return [], []
    pairs = re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', read_text(pvd))
    bad = [name for _, name in pairs if not SNAPSHOT_NAME.fullmatch(name)
           or not name.endswith(".vtu")]
    if bad:
        raise RunFolderError(f"{shown(pvd)}: the entry {shown(bad[0])} is not a snapshot of "
                             "this folder (step_NNNNN.vtu beside series.pvd): not read")
    try:
        times = [float(t) for t, _ in pairs]
    except ValueError:
        raise RunFolderError(f"{shown(pvd)}: a timestep that is not a number") from None
    return [regular_file(snaps / name, "snapshot") for _, name in pairs], times


def _decode_vtk(attrs: str, body: str, expected: int | None = None) -> NDArray:
    """A DataArray's values, binary (zlib, base64, UInt64 header) or ASCII."""
    dtype = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4",
             "UInt8": "u1"}[re.search(r'type="(\w+)"', attrs).group(1)]  # type: ignore[union-attr]
    if 'format="binary"' not in attrs:
        return np.array(body.split(), dtype=dtype)
    text = body.strip()
    head = np.frombuffer(base64.b64decode(text[:44]), dtype="<u8")  # one block: 4 UInt64
    if head.size != 4 or head[0] != 1:
        raise ValueError("only the one-block files that pysph-edu writes are read")
    if expected is not None and int(head[1]) != expected * np.dtype(dtype).itemsize:
        raise ValueError(f"a block of {int(head[1])} bytes where the points need "
                         f"{expected * np.dtype(dtype).itemsize}")
    inflate = zlib.decompressobj()  # never more than the header says: no zlib bomb
    raw = inflate.decompress(base64.b64decode(text[44:]), int(head[1]))
    if len(raw) != int(head[1]) or inflate.unconsumed_tail:
        raise ValueError("a block that does not match its header (truncated or damaged)")
    return np.frombuffer(raw, dtype=dtype).copy()


def read_vtu(path: Path) -> dict[str, NDArray]:
    """The point data of a .vtu written by pysph-edu (binary or ASCII), as arrays."""
    try:
        return _read_vtu(Path(path))
    except RunFolderError:
        raise
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError, AttributeError,
            zlib.error, binascii.Error) as err:
        raise RunFolderError(f"{path}: not a complete .vtu file of pysph-edu "
                             f"({type(err).__name__}: {err})") from None


def _read_vtu(path: Path) -> dict[str, NDArray]:
    text = read_text(path)
    if not text.rstrip().endswith("</VTKFile>"):
        raise ValueError("the file ends before </VTKFile>")
    n = int(re.search(r'NumberOfPoints="(\d+)"', text).group(1))  # type: ignore[union-attr]
    out: dict[str, NDArray] = {}
    for attrs, body in re.findall(r"<DataArray ([^>]*)>([^<]*)</DataArray>", text):
        name = re.search(r'Name="([^"]+)"', attrs).group(1)  # type: ignore[union-attr]
        comps = int(re.search(r'NumberOfComponents="(\d+)"', attrs).group(1)) \
            if "NumberOfComponents" in attrs else 1
        values = _decode_vtk(attrs, body, n * comps)
        out[name] = values.reshape(-1, comps) if comps > 1 else values
    out["x"] = out.pop("Points")[:, :2]
    for key in ("connectivity", "offsets", "types"):
        out.pop(key, None)
    return out
