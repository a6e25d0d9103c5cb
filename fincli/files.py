"""Writing files so that a full disk, a read-only file system or a forbidden path is one
sentence, and an earlier file is never left half-overwritten.

Every file fincli writes goes to a temporary name beside its target and is renamed over the
target only once it is complete; on any failure the temporary file is removed and the
`OSError` becomes a `WriteError` naming the path in the system's words, and for a full disk
the sizes: `results/A-5L.h5: no space left on device (87.2 MB needed, 2.4 MB free)`.
`check_writable` finds an output that cannot be written before any work is done.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
from pathlib import Path

TMP_TAG = ".tmp"
NO_SPACE = (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC))


class WriteError(RuntimeError):
    """A file that could not be written: `PATH: what went wrong`; `errno` is the system's."""

    def __init__(self, message: str, errno_: int | None = None):
        super().__init__(message)
        self.errno = errno_

    @property
    def no_space(self) -> bool:
        return self.errno in NO_SPACE


def temp_path(path: Path) -> Path:
    """The temporary name beside `path` that a write goes to first (`.name.PID.tmp.ext`)."""
    return path.with_name(f".{path.name}.{os.getpid()}{TMP_TAG}{path.suffix}")


def free_bytes(path: str | Path) -> int | None:
    """Free bytes on the file system that holds `path` (or its nearest existing parent)."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return shutil.disk_usage(p).free
    except OSError:
        return None


def _mb(n: int) -> str:
    """A size in MB (kB below one MB)."""
    return f"{n / 1e6:.1f} MB" if n >= 1e6 else f"{n / 1e3:.0f} kB"


def describe(path: str | Path, exc: OSError, needed: int | None = None) -> str:
    """One sentence for a failed write of `path`."""
    if exc.errno in NO_SPACE:
        free = free_bytes(path)
        sizes = [f"{_mb(needed)} needed"] if needed else []
        if free is not None:
            sizes.append(f"{_mb(free)} free")
        return f"{path}: no space left on device" + (f" ({', '.join(sizes)})" if sizes else "")
    return f"{path}: {exc.strerror or exc}".rstrip()


@contextlib.contextmanager
def atomic(path: str | Path, needed: int | None = None):
    """Yield a temporary path to write `path` to; rename it over `path` when the block ends
    without error, remove it otherwise. OSErrors become a `WriteError` for `path`."""
    path = Path(path)
    tmp = temp_path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()                  # first, so that the free space is measured without it
        raise WriteError(describe(path, exc, needed), exc.errno) from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write `data` to `path` atomically, synced to the disk before the rename."""
    with atomic(path, needed=len(data)) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())


def check_writable(path: str | Path, directory: bool = False) -> None:
    """Raise a `WriteError` now if the file `path` (or, with `directory`, files in the folder
    `path`) cannot be written: its folder cannot be made, or a file cannot be created in it."""
    path = Path(path)
    if not directory and path.is_dir():
        raise WriteError(f"{path}: is a folder; give the result a file name (such as {path / 'result.h5'})")
    folder = path if directory else path.parent
    probe = temp_path(folder / ".fincli-write-check")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with open(probe, "wb"):
            pass
    except OSError as exc:
        raise WriteError(f"{path}: cannot be written there ({exc.strerror or exc})", exc.errno) from None
    finally:
        with contextlib.suppress(OSError):
            probe.unlink()


def space_warning(path: str | Path, needed: int) -> str | None:
    """A sentence when the file system of `path` has clearly less room than `needed` bytes."""
    free = free_bytes(path)
    if free is None or free >= needed:
        return None
    return (f"{path}: the result needs about {_mb(needed)} and only {_mb(free)} is free; "
            "the write will fail unless space is made")
