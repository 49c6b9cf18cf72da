"""Report output: written atomically to a file, in place to a device or FIFO."""
from __future__ import annotations

import os
import stat
import threading
from pathlib import Path

import pytest

from arcsmm.conformance.report.formats import write_text


def test_a_report_file_is_replaced_whole(tmp_path: Path) -> None:
    target = tmp_path / "report.txt"
    target.write_text("old, longer content\n")
    write_text("new\n", target)
    assert target.read_text() == "new\n"
    assert [p.name for p in tmp_path.iterdir()] == ["report.txt"]      # no temporary file left


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_written_in_place_not_replaced(tmp_path: Path) -> None:
    # `-o /dev/null` or a named pipe: replacing it by a renamed file would, as root, turn
    # /dev/null into a regular file for the whole machine. A FIFO stands in for the device.
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received: list[str] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_text()), daemon=True)
    reader.start()
    write_text("report\n", fifo)
    reader.join(timeout=10)
    assert received == ["report\n"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]
