"""arcsmm/output_files.py: every output whole or not at all, a device or FIFO written in place,
never over the command's own input; and the commands that write through it."""
from __future__ import annotations

import errno
import os
import stat
import threading
from importlib import resources
from pathlib import Path

import pytest

from arcsmm.cli import main
from arcsmm.output_files import OutputError, Unwritable, refuse_inputs, replacing, settle, write_output

EXAMPLES = Path(str(resources.files("arcsmm.generator.examples")))


def read_fifo(path: Path, got: list[bytes]) -> threading.Thread:
    def reader() -> None:
        with open(path, "rb") as fifo:
            got.append(fifo.read())
    thread = threading.Thread(target=reader, daemon=True)
    thread.start()
    return thread


def test_a_fifo_is_written_in_place_and_stays_a_fifo(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    thread = read_fifo(fifo, got)
    write_output(fifo, "report\n")
    thread.join(5)
    assert got == [b"report\n"] and stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]       # no temporary file beside it


def test_a_write_that_fails_leaves_the_old_file_and_no_temporary_one(tmp_path):
    target = tmp_path / "report.txt"
    target.write_text("the old report")
    with pytest.raises(Unwritable, match=r"cannot write .*report.txt: No space left on device"):
        with replacing(target) as path:
            Path(path).write_text("half")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert target.read_text() == "the old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.txt"]


def test_a_replaced_file_keeps_its_permissions_and_a_new_one_gets_the_umasks(tmp_path):
    old = tmp_path / "old.txt"
    old.write_text("x")
    old.chmod(0o640)
    write_output(old, "y")
    assert stat.S_IMODE(old.stat().st_mode) == 0o640 and old.read_text() == "y"
    umask = os.umask(0o022)
    try:
        new = tmp_path / "new.mcap"
        written = tmp_path / "tmp.mcap"
        written.write_bytes(b"trace")
        written.chmod(0o600)                         # as tempfile.mkstemp makes it
        settle(str(written), new)
        assert stat.S_IMODE(new.stat().st_mode) == 0o644 and not written.exists()
    finally:
        os.umask(umask)


def test_an_output_that_is_an_input_is_refused(tmp_path):
    source = tmp_path / "t.mcap"
    source.write_bytes(b"x")
    with pytest.raises(OutputError, match="that is also the trace"):
        refuse_inputs(tmp_path / "." / "t.mcap", {"trace": source})
    with pytest.raises(OutputError):                      # not there yet: the same path all the same
        refuse_inputs(tmp_path / "a.lua", {"--trace file": tmp_path / "a.lua"})
    refuse_inputs(tmp_path / "other.txt", {"trace": source})
    refuse_inputs("-", {"trace": source})


def test_check_and_generate_refuse_to_write_over_their_input(tmp_path, capsys):
    trace = tmp_path / "demo.mcap"
    assert main(["demo", "--trace", str(trace), "--program", str(tmp_path / "demo.lua")]) == 0
    before = trace.read_bytes()
    assert main(["check", str(trace), "-o", str(trace)]) == 2
    assert trace.read_bytes() == before
    job = tmp_path / "job.yaml"
    job.write_text((EXAMPLES / "vision_pick.yaml").read_text())
    assert main(["generate", str(job), "-o", str(job)]) == 2
    assert job.read_text() == (EXAMPLES / "vision_pick.yaml").read_text()
    err = capsys.readouterr().err
    assert f"{trace}: that is also the trace {trace}; write the output to another file" in err
    assert f"{job}: that is also the job spec" in err


def test_check_annotate_writes_into_a_fifo_in_place(tmp_path, capsys):
    trace = tmp_path / "demo.mcap"
    assert main(["demo", "--trace", str(trace), "--program", str(tmp_path / "demo.lua")]) == 0
    fifo = tmp_path / "annotated"
    os.mkfifo(fifo)
    got: list[bytes] = []
    thread = read_fifo(fifo, got)
    assert main(["check", str(trace), "--annotate", str(fifo)]) == 0
    thread.join(10)
    assert got and got[0].startswith(b"\x89MCAP0\r\n") and stat.S_ISFIFO(os.stat(fifo).st_mode)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("argv", [["schema", "job"], ["--help"], ["generate", "--help"]])
def test_a_full_standard_output_is_one_line_and_exit_2_not_an_internal_error(argv):
    # --help too: argparse's own printing swallows the write error and exits 0.
    import subprocess
    import sys
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "arcsmm", *argv], stdout=full, stderr=subprocess.PIPE,
                              text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr == "arcsmm: error: cannot write an output (standard output or a file): No space left on device\n"


def test_a_closed_standard_output_is_no_crash():
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-c", "import os, sys; os.close(1); sys.stdout = None\n"
                           "from arcsmm.cli import main; sys.exit(main(['schema', 'job']))"],
                          stderr=subprocess.PIPE, text=True, timeout=60)
    assert (done.returncode, done.stderr) == (0, "")
