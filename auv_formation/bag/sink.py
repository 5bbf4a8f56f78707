"""The bag writer's file stream: every record reaches the operating system at once (nothing
is buffered in the process, so a writer killed with SIGKILL leaves every finished chunk on
disk), and a failed write (a full disk) is one :class:`BagWriteError` naming the file, after
which nothing more is written."""

from __future__ import annotations

import errno
import io
import os
from pathlib import Path

__all__ = ["BagWriteError", "UnbufferedSink"]


class BagWriteError(OSError):
    """Writing the bag's file failed (a full disk, an I/O error). The file keeps what was
    written before (every chunk, and every record of the chunk being written that reached
    the disk); nothing more is written. :attr:`path` is the file, :attr:`cause` the error."""

    def __init__(self, path: Path, cause: OSError) -> None:
        self.path, self.cause = path, cause
        what = "the disk is full" if cause.errno in (errno.ENOSPC, errno.EDQUOT) else \
            "the file size limit was reached" if cause.errno == errno.EFBIG else \
            f"writing failed ({cause.strerror or cause})"
        super().__init__(cause.errno, f"{what}: cannot write {path}")
        self.what = what


class UnbufferedSink:
    """Write-through file stream: every record the MCAP writer emits reaches the OS at once."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._raw = io.FileIO(path, "xb")
        self._pos = 0
        self.failed: BagWriteError | None = None

    def write(self, data: bytes | bytearray | memoryview) -> int:
        if self.failed is not None:
            raise self.failed
        view = memoryview(data)
        size = view.nbytes
        done = 0
        try:
            while done < size:
                done += self._raw.write(view[done:]) or 0
        except OSError as exc:  # what reached the file stays there: recover salvages it
            self._pos += done
            self.failed = BagWriteError(self.path, exc)
            raise self.failed from exc
        self._pos += size
        return size

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        """Nothing is buffered here."""

    def fsync(self) -> None:
        os.fsync(self._raw.fileno())

    def close(self) -> None:
        self._raw.close()
