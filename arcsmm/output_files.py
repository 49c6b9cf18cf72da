"""Every file the tool writes: whole or not at all, a device in place, never over its own input.

An output is written to a temporary file beside it and moved into place once complete, so a full
disk or a failure midway leaves the file that was there as it was and no half-written one (the
temporary file is removed). A device or FIFO (`-o /dev/null`, a pipe) is written into, once
complete: renaming a file over it would swap /dev/null for a regular file when run as root. An output that
is one of the command's own inputs is refused before anything is written. Every failure is one
line naming the file (:class:`OutputError`, a usage error: exit 2), never a traceback.
"""
from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from typing import Iterator, Mapping

from arcsmm.errors import UsageError


class OutputError(UsageError):
    """An output file that cannot be written, or that would overwrite an input."""


class Unwritable(OutputError):
    """``path`` could not be written, for ``reason`` (the system's words: No space left on device)."""

    def __init__(self, path: str, exc: OSError) -> None:
        self.path, self.reason = path, exc.strerror or str(exc)
        super().__init__(f"cannot write {path}: {self.reason}")


def is_special(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is there and is neither a regular file nor a directory (a device, a FIFO)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def refuse_inputs(output: str | os.PathLike[str] | None, inputs: Mapping[str, str | os.PathLike[str] | None]) -> None:
    """Refuse ``output`` when it is the same file as one of ``inputs`` (what each is -> its path)."""
    if output is None or os.fspath(output) == "-" or is_special(output):
        return
    for what, source in inputs.items():
        if source is None:
            continue
        same = os.path.abspath(output) == os.path.abspath(source)
        with contextlib.suppress(OSError):
            same = same or os.path.samefile(output, source)
        if same:
            raise OutputError(f"{os.fspath(output)}: that is also the {what}; write the output to another file")


def settle(written: str, target: str | os.PathLike[str]) -> None:
    """Put the finished file ``written`` (a temporary file of the caller's, beside ``target``) in
    ``target``'s place: copied into a device or FIFO, else moved over it with the old file's
    permissions (a new file gets the umask's, not the temporary file's 0600)."""
    path = os.fspath(target)
    try:
        if is_special(path):
            with open(written, "rb") as source, open(path, "wb") as out:
                while chunk := source.read(1 << 20):
                    out.write(chunk)
            os.remove(written)
            return
        try:
            mode = stat.S_IMODE(os.stat(path).st_mode)
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(written, mode)
        os.replace(written, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.remove(written)
        raise Unwritable(path, exc) from None


def temporary_for(target: str | os.PathLike[str]) -> str:
    """A new empty file to write ``target``'s content to, for :func:`settle`: beside it, so that
    settling is one rename (for a device or FIFO, in the temporary directory: an MCAP writer seeks,
    which a FIFO cannot)."""
    path = os.fspath(target)
    directory = tempfile.gettempdir() if is_special(path) else os.path.dirname(os.path.abspath(path))
    try:
        fd, temporary = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=directory)
    except OSError as exc:
        raise Unwritable(path, exc) from None
    os.close(fd)
    return temporary


@contextlib.contextmanager
def replacing(target: str | os.PathLike[str]) -> Iterator[str]:
    """The path to write ``target``'s new content to (:func:`temporary_for`), put in place by
    :func:`settle` when the block ends without an error and removed when it fails."""
    path = os.fspath(target)
    temporary = temporary_for(path)
    try:
        yield temporary
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.remove(temporary)
        if isinstance(exc, OSError):
            raise Unwritable(path, exc) from None
        raise
    settle(temporary, path)


def write_output(target: str | os.PathLike[str], data: str | bytes) -> None:
    """``data`` (text is written as UTF-8) as the whole content of ``target``."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with replacing(target) as path, open(path, "wb") as out:
        out.write(raw)
