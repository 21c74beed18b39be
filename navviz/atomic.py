"""Outputs that a kill cannot destroy: written beside the target, renamed over it at the end.

``partial_file(out)`` yields a hidden path beside ``out`` (``.NAME.partial<pid>``) and renames
it to ``out`` when the block ends without error (deleting it otherwise); ``staged_folder(out)``
does the same for a whole folder, swapping it with an existing one in a single
``renameat2(RENAME_EXCHANGE)`` where the kernel offers it. A kill at any moment leaves the old
output intact or the new one complete, plus at most a hidden partial to delete.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from navviz.errors import NavvizError

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def partial_path(out: Path) -> Path:
    """The hidden file beside ``out`` that is written first."""
    return out.with_name(f".{out.name}.partial{os.getpid()}")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def commit_file(partial: Path, out: Path) -> None:
    """fsync ``partial`` and rename it over ``out`` (all or nothing)."""
    _fsync(partial)
    os.replace(partial, out)
    _fsync(out.parent)


@contextlib.contextmanager
def partial_file(out: Path | str) -> Iterator[Path]:
    """Write to the yielded path; it becomes ``out`` when the block succeeds."""
    out = Path(out)
    if out.is_dir():
        raise NavvizError(f"{out}: is a folder; give a file path")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = partial_path(out)
    try:
        yield tmp
        commit_file(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two existing paths (Linux renameat2); False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    return False


def replace_folder(new: Path, out: Path) -> None:
    """Put folder ``new`` at ``out``; an existing ``out`` stays whole until the swap, then is removed."""
    if not out.exists():
        os.replace(new, out)
    elif _exchange(new, out):
        shutil.rmtree(new)  # now the old folder
    else:  # two renames: a kill between them leaves both, hidden, beside ``out``
        old = out.with_name(f".{out.name}.replaced{os.getpid()}")
        os.replace(out, old)
        os.replace(new, out)
        shutil.rmtree(old)
    _fsync(out.parent)


@contextlib.contextmanager
def staged_folder(out: Path | str) -> Iterator[Path]:
    """Write a folder at the yielded path; it replaces ``out`` when the block succeeds."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.partial{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        yield tmp
        replace_folder(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
