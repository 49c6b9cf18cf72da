"""Every file the tool reads: what kind it is, refused in one line when it is the wrong one, and
read bounded (the one opener of job specs, programs, scenes, libraries and captures).

A user gives `generate` a program, `run` a trace, `check` a job spec: the error then names what the
file is and which command takes it, instead of a parser's complaint about its contents. Only the
first bytes are read, and only from a regular file (a FIFO or a device is never opened), so the
look costs nothing and cannot hang. What a kind is not sure of (a text that is neither), it leaves
to the command's own reader and its own message.
"""
from __future__ import annotations

import os
import stat
from pathlib import Path

from arcsmm.errors import UsageError

MCAP_MAGIC = b"\x89MCAP0\r\n"
PCAP_MAGICS = (b"\xd4\xc3\xb2\xa1", b"\xa1\xb2\xc3\xd4", b"\x4d\x3c\xb2\xa1", b"\xa1\xb2\x3c\x4d")
PCAPNG_MAGIC = b"\x0a\x0d\x0d\x0a"
SNIFF_BYTES = 4096
SPECIAL = {stat.S_IFIFO: "a FIFO (named pipe)", stat.S_IFCHR: "a character device", stat.S_IFBLK: "a block device",
           stat.S_IFSOCK: "a socket"}

# What each kind is, and which commands take it.
WHAT = {
    "trace": "an MCAP trace: `arcsmm check`, `arcsmm info` and `arcsmm replay` read it",
    "capture": "a packet capture: `arcsmm import-pcap` turns it into a trace",
    "program": "a Lua program: `arcsmm lint` checks it, `arcsmm run` runs it, `arcsmm deploy` sends it",
    "spec": "a YAML or JSON document (a job spec for `arcsmm generate` / `run`, or a scene for --scene)",
}


def kind_of(path: str | os.PathLike[str]) -> str:
    """``missing``, ``directory``, what a special file is (``a FIFO (named pipe)``, ...), ``unreadable``, or what the
    file holds: ``trace``, ``capture``, ``program``, ``spec``, else ``other``."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "missing"
    except OSError:
        return "unreadable"
    if stat.S_ISDIR(mode):
        return "directory"
    if not stat.S_ISREG(mode):
        return SPECIAL.get(stat.S_IFMT(mode), "special")
    try:
        with open(path, "rb") as f:
            head = f.read(SNIFF_BYTES)
    except OSError:
        return "unreadable"
    if head.startswith(MCAP_MAGIC):
        return "trace"
    if head[:4] in PCAP_MAGICS or head.startswith(PCAPNG_MAGIC):
        return "capture"
    suffix = Path(path).suffix.lower()
    if suffix == ".lua":
        return "program"
    if suffix in (".yaml", ".yml", ".json"):
        return "spec"
    text = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if text.startswith((b"--", b"local ", b"require", b"return function")):
        return "program"
    return "other"


def expect(path: str | os.PathLike[str], wanted: tuple[str, ...], what: str) -> None:
    """Refuse ``path`` in one line (UsageError, exit 2) when it is missing, not a file, or plainly
    of another kind than ``wanted`` (``what`` names what the command needs, e.g. "a job spec")."""
    kind = kind_of(path)
    shown = printable(path)
    if kind == "missing":
        raise UsageError(f"{shown}: not found")
    if kind == "directory":
        raise UsageError(f"{shown} is a directory, not a regular file: give {what}")
    if kind in SPECIAL.values() or kind == "special":
        raise UsageError(f"{shown} is {'not a regular file' if kind == 'special' else kind + ', not a regular file'}: "
                         f"give {what}")
    if kind == "unreadable":
        raise UsageError(f"{shown}: cannot be read (permission denied?)")
    if kind in WHAT and kind not in wanted:
        raise UsageError(f"{shown} is {WHAT[kind]}; this command needs {what}")


# What each kind of input may hold at most (docs/contracts.md, "Input files"): far beyond any real
# one, and far below what would exhaust the machine. Traces are streamed, never read whole.
MAX_BYTES = {
    "job spec": 16 << 20,
    "program": 16 << 20,
    "scene": 16 << 20,
    "library": 16 << 20,
    "capture": 1 << 30,
}


def read_input(path: str | os.PathLike[str], kind: str, wanted: tuple[str, ...], what: str) -> bytes:
    """The bytes of an input file of ``kind`` (a key of MAX_BYTES), refused in one line
    (UsageError, exit 2) when :func:`expect` refuses it, when it cannot be read, or when it holds
    more than MAX_BYTES[kind]; never opened when it is not a regular file."""
    expect(path, wanted, what)
    limit = MAX_BYTES[kind]
    try:
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise UsageError(f"{printable(path)}: cannot read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise UsageError(f"{printable(path)}: more than {limit >> 20} MiB, more than a {kind} can be "
                         f"(the limit: arcsmm/input_files.py)")
    return data


def printable(path: str | os.PathLike[str]) -> str:
    """A path as it can be shown on any terminal: bytes that are not text in the file system's
    encoding (a name that is not UTF-8) as \\xNN escapes, never an encoding error."""
    text = os.fsdecode(path) if not isinstance(path, str) else path
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
