"""Output folders: checked before computing, locked while written, filled atomically.

* :func:`check_out_dir` refuses, before any simulation, an output path that is a
  file or a device, that lies under a file, or whose folder cannot be written.
* :func:`locked` takes an exclusive, non-blocking lock on ``DIR/.ringnav.lock``
  (``fcntl.flock``); a second writer into the same folder is refused with one
  line instead of interleaving its files with the first one's. The lock is
  re-entrant within a process (the CLI holds it while the library writes).
* :func:`staged` collects a run's files in a fresh hidden folder inside ``DIR``;
  when all are written it removes the files a run owns (:data:`RUN_FILES`, so no
  stale ``events.csv`` or PNG survives a rerun) and renames the new ones into
  place with :func:`os.replace`. On an error or Ctrl-C the staging folder is
  removed and ``DIR`` is left as it was.
* :func:`atomic_path` does the same for a single file.
"""

from __future__ import annotations

import errno
import logging
import os
import shutil
import stat
import tempfile
import uuid
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from fnmatch import fnmatch
from pathlib import Path
from typing import Any

from ringnav.core.errors import ConfigError

logger = logging.getLogger(__name__)

#: The lock file of an output folder.
LOCK_NAME = ".ringnav.lock"
#: The files a single run writes in its folder (glob patterns).
SINGLE_RUN_FILES: tuple[str, ...] = (
    "timeseries.csv",
    "timeseries.parquet",
    "timeseries.units.json",
    "metrics.json",
    "scenario.json",
    "events.csv",
    "events.units.json",
    "*.png",
    "animation*.gif",
)
#: The files a fleet run writes beyond those (``robot_<i>``: one per robot).
FLEET_RUN_FILES: tuple[str, ...] = (
    "fleet.csv", "fleet.units.json", "robot_[0-9]*.csv", "robot_[0-9]*.units.json",
)  # fmt: skip
#: The files a run owns in its folder, of either kind: removed before a rerun's land, so
#: a single run into a fleet run's folder (or the reverse) leaves no file of the other.
RUN_FILES: tuple[str, ...] = (*SINGLE_RUN_FILES, *FLEET_RUN_FILES)
_STAGING = ".ringnav-staging-"

_held: dict[str, int] = {}
_NO_LOCKS = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EINVAL}
#: A full disk, a quota, a file size limit, a failing device.
_DISK_FAULTS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO}


def _kind(path: Path) -> str:
    mode = path.stat().st_mode
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode) or stat.S_ISSOCK(mode):
        return "a pipe or socket"
    return "a file"


def check_out_dir(path: Path, field: str = "--out") -> None:
    """Raise :class:`ConfigError` unless ``path`` is, or can be made, a writable folder.

    Nothing is created: the check probes the folder itself when it exists, or
    its nearest existing parent, with a temporary file that is removed at once.
    """
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            raise ConfigError(field, f"{path} is {_kind(path)}, not a folder; give a folder path")
        _probe(path, path, field)
        return
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(
            field, f"{path} cannot be created: {parent} is {_kind(parent)}, not a folder"
        )
    _probe(parent, path, field)


def _probe(folder: Path, target: Path, field: str) -> None:
    try:
        fd, name = tempfile.mkstemp(prefix=".ringnav-probe-", dir=folder)
    except OSError as exc:
        where = "" if folder == target else f" (in {folder})"
        raise ConfigError(
            field, f"{target} is not writable{where}: {exc.strerror or exc}"
        ) from None
    os.close(fd)
    os.unlink(name)


@contextmanager
def locked(folder: Path, field: str = "--out", *, name: str = LOCK_NAME) -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (created if missing) for the block.

    A folder created here that holds nothing but the lock file at the end (the
    block failed before writing) is removed again. ``name`` is the lock file in
    ``folder``: another name locks one target in it (a bag beside others).

    Raises
    ------
    ConfigError
        One line when another process holds the lock.
    """
    folder = Path(folder)
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    key = str(folder.resolve() / name)
    if key in _held:
        _held[key] += 1
        try:
            yield
        finally:
            _held[key] -= 1
        return
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        yield
        return
    with open(folder / name, "a", encoding="utf-8") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError(
                field,
                f"{folder} is being written by another ringnav process; "
                "wait for it to finish or choose another folder",
            ) from None
        except OSError as exc:
            if exc.errno not in _NO_LOCKS:
                raise
            lockable = False  # a file system without locks (some network mounts)
        else:
            lockable = True
        if not lockable:
            yield
            return
        _held[key] = 1
        try:
            yield
        finally:
            del _held[key]
            if created and [p.name for p in folder.iterdir()] == [name]:
                # nothing was written: leave no empty folder behind
                (folder / name).unlink()
                folder.rmdir()
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


@contextmanager
def checked_out(out: str | Path, field: str = "--out") -> Iterator[None]:
    """:func:`check_out_dir` now, then hold the folder's :func:`locked` for the block."""
    check_out_dir(Path(out), field)
    with locked(Path(out), field):
        yield


def owned_files(folder: Path, patterns: Iterable[str] = RUN_FILES) -> list[Path]:
    """The files in ``folder`` that match one of ``patterns`` (sorted)."""
    pats = tuple(patterns)
    if not folder.is_dir():
        return []
    return sorted(
        p for p in folder.iterdir() if p.is_file() and any(fnmatch(p.name, x) for x in pats)
    )


@contextmanager
def staged(folder: Path, owned: Iterable[str] = RUN_FILES) -> Iterator[Path]:
    """Yield an empty staging folder; on success, publish its files into ``folder``.

    Publishing removes the files of ``folder`` that match ``owned`` and that the
    new run does not write, then moves every staged file in with
    :func:`os.replace` (atomic per file: a reader sees the old file or the new
    one, never a part). On any exception (Ctrl-C included) nothing in
    ``folder`` changes.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=_STAGING, dir=folder))
    logger.debug("staging outputs in %s", stage)
    try:
        with naming(folder, stage):
            yield stage
            fresh = sorted(stage.iterdir())
            names = {p.name for p in fresh}
            for old in owned_files(folder, owned):
                if old.name not in names:  # stale: this run does not write it
                    old.unlink()
            for new in fresh:
                os.replace(new, folder / new.name)
        logger.info("published %d files from %s into %s", len(fresh), stage.name, folder)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


@contextmanager
def naming(path: Path, stand_in: Path | None = None) -> Iterator[None]:
    """Give an :class:`OSError` raised in the block the name ``path`` if it names no file.

    A write through an open file (``np.savetxt``, a Parquet writer) reports a
    full disk (``ENOSPC``) or an I/O fault (``EIO``) without saying which file;
    the one-line CLI error should. An error that names ``stand_in`` (the
    temporary name or staging folder of ``path``) or a file under it is renamed
    to ``path`` (and the same file under it): the temporary names are gone when
    the error is shown.
    """
    try:
        yield
    except OSError as exc:
        if exc.errno is None:
            raise
        name = _public_name(exc.filename, Path(path), stand_in)
        if name is None:
            raise
        # a writer's own wording of a disk fault ("Error writing bytes to file. Detail:
        # [errno 28] ...", HDF5's paragraph) gives way to the system's one line
        what = os.strerror(exc.errno) if exc.errno in _DISK_FAULTS else exc.strerror
        raise OSError(exc.errno, what or str(exc), name) from exc


def _public_name(filename: object, path: Path, stand_in: Path | None) -> str | None:
    """What :func:`naming` calls the file ``filename`` (None: keep its own name)."""
    if filename is None:
        return str(path)
    if stand_in is None or not isinstance(filename, str | os.PathLike):
        return None
    try:
        rest = Path(os.path.abspath(os.fsdecode(filename))).relative_to(os.path.abspath(stand_in))
    except ValueError:
        return None
    return str(path / rest) if rest.parts else str(path)


def temp_name(path: Path) -> Path:
    """A fresh hidden name next to ``path`` that keeps its suffix (``.x.1a2b.tmp.png``)."""
    return path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}.tmp{path.suffix}")


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` when the block succeeds.

    The temporary file is removed on any exception (Ctrl-C included).
    """
    path = Path(path)
    tmp = temp_name(path)
    try:
        with naming(path, tmp):
            yield tmp
            os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def save_figure(fig: Any, path: Path, **kwargs: Any) -> None:
    """``fig.savefig(path, **kwargs)`` through a temporary name (the suffix picks the format)."""
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, **kwargs)


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file and a rename."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, "utf-8")


def describe_os_error(exc: OSError) -> str:
    """One line for an I/O error: the path(s) and what went wrong."""
    what = " ".join((exc.strerror or str(exc) or type(exc).__name__).split())
    if exc.filename is None:
        return what
    where = str(exc.filename)
    if getattr(exc, "filename2", None) is not None:
        where += f" -> {exc.filename2}"
    return f"{where}: {what}"
