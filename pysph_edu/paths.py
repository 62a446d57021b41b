"""Names that become paths, and files kept inside their folder.

Every name that a user gives and that becomes a folder or a file name (a case's
``name``, a sweep's ``name``, a variant's ``label``) goes through :func:`safe_name`;
every file a run writes or removes goes through :func:`inside`, which follows no
symbolic link. A run folder is held by one run at a time (:func:`lock_folder`).
"""

from __future__ import annotations

import errno
import json
import os
import re
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import CaseError, RunFolderError

NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.+=-]{0,119}"
"""A name that is one path component: it starts with a letter or a digit (so it is never
``.``, ``..`` or hidden), and holds no separator, space or control character."""

NAME_RULE = "letters, digits and _ . + = -, starting with a letter or digit, up to 120 characters"


def is_safe_name(text: object) -> bool:
    """Whether ``text`` may be used as one folder or file name (:data:`NAME_PATTERN`)."""
    return isinstance(text, str) and re.fullmatch(NAME_PATTERN, text) is not None


def safe_name(text: object, what: str) -> str:
    """``text`` if it is a safe folder name, else a one-line :class:`CaseError` naming
    ``what`` (for instance ``"sweeps/x.toml: [sweep] name"``)."""
    if not is_safe_name(text):
        raise CaseError(f"{what} = {text!r}: not a folder name; allowed: {NAME_RULE}")
    assert isinstance(text, str)
    return text


def inside(folder: Path, relative: str | Path) -> Path:
    """``folder / relative``, refused unless it stays inside ``folder`` with no symbolic
    link on the way (the folder itself may be one: the user named it)."""
    rel = Path(relative)
    if rel.is_absolute() or any(part in ("..", "") for part in rel.parts) or not rel.parts:
        raise RunFolderError(f"{folder}: {str(relative)!r} is not a name inside the folder")
    path = folder
    for part in rel.parts:
        path = path / part
        if path.is_symlink():
            raise RunFolderError(f"{path}: a symbolic link inside a run folder; a run writes "
                                 "and removes files only inside its own folder (remove the "
                                 "link, or give another --out)")
    return path


LOCK = "run.lock"
"""The file a run holds in its folder while it writes there: its pid, host and start."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # somebody else's process: alive
        return True
    return True


def _read_lock(path: Path) -> dict[str, object]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


@contextmanager
def lock_folder(folder: Path, note: list[str] | None = None) -> Iterator[Path]:
    """Hold ``folder/run.lock`` (created exclusively) while a run writes there.

    A second run into the same folder is refused in one line. A lock left by a
    process of this machine that no longer runs (a run killed with ``kill -9``) is
    taken over, and that is said in ``note``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    path = inside(folder, LOCK)
    me = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}
    for _ in range(3):
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            held = _read_lock(path)
            pid, host = held.get("pid"), held.get("host")
            if isinstance(pid, int) and host == me["host"] and not _alive(pid):
                if note is not None:
                    note.append(f"{path}: a stale lock of process {pid}, which no longer runs "
                                "(killed?), was removed")
                path.unlink(missing_ok=True)
                continue
            if not held and time.time() - path.stat().st_mtime > 10.0:
                if note is not None:  # empty or damaged, and old: no run is writing it
                    note.append(f"{path}: a damaged lock file was removed")
                path.unlink(missing_ok=True)
                continue
            who = f"process {pid} on {host}" if pid else "another process"
            raise RunFolderError(f"{folder}: another run ({who}) is writing into this folder; "
                                 f"wait for it, or give another --out (if none runs, remove "
                                 f"{path})") from None
        except OSError as err:
            if err.errno in (errno.EROFS, errno.EACCES, errno.ENOSPC):
                raise RunFolderError(f"{folder}: cannot write there: {err.strerror}") from None
            raise
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(me, fh)
        break
    else:
        raise RunFolderError(f"{folder}: could not take the run lock {path}")
    try:
        yield path
    finally:
        if _read_lock(path).get("pid") == me["pid"]:
            path.unlink(missing_ok=True)
