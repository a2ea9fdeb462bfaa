"""One writer per run directory: an advisory lock that ``train`` and ``resume`` hold.

The lock is ``fcntl.flock`` on ``RUN_DIR/run.lock`` (POSIX), taken without waiting: a second
``ggp train --out DIR`` or ``ggp resume DIR`` while one runs is refused with a
:class:`RunInUseError` that names the holder's pid (written into the file). The kernel drops a
flock when its process dies, however it dies (SIGKILL included), so a ``run.lock`` left behind
is not a lock: the next writer takes it and overwrites the pid. The file is removed on release.
:meth:`RunLock.held` tells, without taking it, whether a live process holds it (``ggp runs``'
"in progress").

Where ``fcntl`` is missing (Windows) or the file system has no locks, the run goes on unlocked
(the latter with a warning).
"""

from __future__ import annotations

import json
import os
import socket
import time
import warnings
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

__all__ = ["LOCK_NAME", "RunInUseError", "RunLock"]

LOCK_NAME = "run.lock"


class RunInUseError(OSError):
    """Another process holds the run directory's lock (its pid is in the message)."""


class RunLock:
    """``with RunLock(run_dir):`` holds ``run_dir``'s lock (made, with the directory, if need be)."""

    def __init__(self, run_dir: str | os.PathLike):
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / LOCK_NAME
        self._fd: int | None = None

    def holder(self) -> str:
        """Who the lock file says holds it (``"pid 123 on host since ..."``), or ``"an unknown process"``."""
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(data["since"])))
            return f"pid {int(data['pid'])} on {data.get('host', '?')}, since {since}"
        except (OSError, ValueError, KeyError, TypeError, OverflowError):
            return "an unknown process"

    def held(self) -> bool | None:
        """Whether a live process holds the lock: False if there is no lock file or only one left by a
        writer that died; None where it cannot be told (no ``fcntl``, a file system without locks).

        It looks by taking the lock shared for an instant (a writer that tries then waits it out).
        """
        if fcntl is None:  # pragma: no cover
            return None
        try:
            fd = os.open(self.path, os.O_RDONLY)
        except FileNotFoundError:
            return False
        except OSError:
            return None
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        except OSError:
            return None
        finally:
            os.close(fd)  # closing drops a lock taken here
        return False

    def acquire(self) -> RunLock:
        if fcntl is None:  # pragma: no cover
            return self
        self.run_dir.mkdir(parents=True, exist_ok=True)
        patience = 3  # tries while a reader's held() may have the lock for an instant
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                if patience:
                    patience -= 1
                    time.sleep(0.05)
                    continue
                raise RunInUseError(
                    f"{self.run_dir} is in use by another ggp train or resume ({self.holder()}); "
                    "wait for it to finish or stop it, or choose another --out"
                ) from None
            except OSError as e:  # a file system without locks (some network mounts): go on, unlocked
                os.close(fd)
                warnings.warn(f"cannot lock {self.path} ({e}); going on without a lock: run one writer at a time here",
                              RuntimeWarning, stacklevel=2)
                return self
            except BaseException:
                os.close(fd)
                raise
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:  # not a file an earlier holder removed between our open and our flock
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "since": time.time()}).encode())
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            os.unlink(self.path)  # while still held: a writer waiting on this file retries on the new one
        except FileNotFoundError:
            pass
        finally:
            os.close(self._fd)  # closing drops the flock
            self._fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
