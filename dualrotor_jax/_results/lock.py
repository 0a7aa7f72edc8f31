"""An output path reserved for one run: ``OUT.h5.lock`` beside it, held exclusively.

The lock is an ``flock`` on the lock file, which the kernel releases when the holder
dies however it dies (SIGKILL included): a second run on the same output is refused
while the first is alive, and a lock file left by a dead run is taken over (and
reported, with the dead run's process id). The lock file records who holds it
(process id, host, start time) for the refusal's message, and is removed when the run
ends. It reserves the path for runs on this machine and for runs on machines sharing
the folder where the file system supports locks (local disks; NFS v4).
"""

from __future__ import annotations

import datetime
import fcntl
import json
import os
import pathlib
import socket
import stat

from .._params.errors import InputError

__all__ = ["OutputLock", "OutputLockedError", "lock_path"]


class OutputLockedError(InputError):
    """The output is reserved by another run that is still alive."""


def lock_path(output) -> pathlib.Path:
    """``OUT.h5.lock`` beside ``OUT.h5``."""
    p = pathlib.Path(output)
    return p.with_name(p.name + ".lock")


def _holder_text(record: dict) -> str:
    if not record:
        return "another process"
    return f"process {record.get('pid', '?')} on {record.get('host', '?')} (since {record.get('started', '?')})"


def _read_record(fd: int) -> dict:
    try:
        raw = os.pread(fd, 4096, 0)
        record = json.loads(raw.decode()) if raw.strip() else {}
        return record if isinstance(record, dict) else {}
    except (OSError, ValueError, UnicodeDecodeError):
        return {}


class OutputLock:
    """Exclusive reservation of ``output`` for one run (a context manager).

    ``stale`` holds the record a dead run left in the lock file, if any.
    """

    def __init__(self, output):
        self.output = pathlib.Path(output)
        self.path = lock_path(self.output)
        self.fd: int | None = None
        self.stale: dict | None = None

    def _open(self) -> int:
        """The lock file, opened or created: never through a symbolic link (its target
        would be overwritten with the lock record), always a plain file."""
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW | os.O_NONBLOCK, 0o666)
        except OSError as exc:
            if self.path.is_symlink():
                raise InputError(f"{self.path} is a symbolic link; a lock file is never written through a link: "
                                 "remove it (or choose another output).") from None
            raise InputError(f"{self.path}: cannot open the lock file ({exc.strerror}).") from None
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise InputError(f"{self.path} exists and is not a plain file; remove it (or choose another output).")
        return fd

    def acquire(self) -> OutputLock:
        for _ in range(5):  # the file we lock may be unlinked by a finishing holder meanwhile
            fd = self._open()
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                record = _read_record(fd)
                os.close(fd)
                raise OutputLockedError(
                    f"{self.output}: being written by {_holder_text(record)}, which holds {self.path.name}; "
                    "wait for that run to end (or stop it) before starting another on this output."
                ) from None
            try:
                current = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:
                current = False
            if not current:
                os.close(fd)
                continue
            previous = _read_record(fd)
            self.stale = previous or None
            record = {
                "pid": os.getpid(),
                "host": socket.gethostname(),
                "started": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                "output": str(self.output),
            }
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(record).encode(), 0)
            self.fd = fd
            return self
        raise OutputLockedError(f"{self.output}: could not reserve {self.path.name} (other runs keep replacing it).")

    def release(self) -> None:
        if self.fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)  # while still holding the lock
        finally:
            os.close(self.fd)
            self.fd = None

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
