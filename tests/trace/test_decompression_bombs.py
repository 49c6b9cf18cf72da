"""Trace reading bounded by the data's own claims (docs/traces.md, "Reading"): a chunk that claims or
inflates to more than a chunk may hold is damage (TRC-001) found before anything is inflated, and
garbage after the magic is refused at its first byte, not walked record by record."""
from __future__ import annotations

import time
from pathlib import Path

import lz4.frame
import pytest
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import Chunk, DataEnd, Footer, Header, Metadata

from arcsmm.conformance.report.checking import check_trace
from arcsmm.conformance.trace.format import METADATA_NAME, TraceMetadata

MAGIC = b"\x89MCAP0\r\n"
GIB = 1 << 30


def mcap_with(tmp_path: Path, name: str, *records, footer: bool = True) -> Path:
    builder = RecordBuilder()
    Header(profile="", library="bomb").write(builder)
    Metadata(name=METADATA_NAME, metadata=TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000").to_dict()).write(builder)
    for record in records:
        record.write(builder)
    if footer:
        DataEnd(data_section_crc=0).write(builder)
        Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(builder)
    path = tmp_path / name
    path.write_bytes(MAGIC + builder.end() + (MAGIC if footer else b""))
    return path


def zstd_bomb(size: int) -> bytes:
    """A zstd frame of ``size`` zero bytes whose header says so (what zstd trusts over any limit)."""
    import io
    compressor = zstandard.ZstdCompressor(level=1, write_content_size=True)
    out = io.BytesIO()
    with compressor.stream_writer(out, size=size, closefd=False) as writer:
        zeros = b"\0" * (1 << 20)
        for _ in range(size >> 20):
            writer.write(zeros)
    return out.getvalue()


@pytest.fixture(scope="module")
def gib_frame() -> bytes:
    return zstd_bomb(GIB)


def judged(path: Path):
    started = time.monotonic()
    run = check_trace(path).run
    return run, time.monotonic() - started


@pytest.mark.parametrize("declared", [4 * GIB, 65 << 20])
def test_a_chunk_that_declares_more_than_a_chunk_may_hold_is_refused_at_once(tmp_path, gib_frame, declared):
    path = mcap_with(tmp_path, "declared.mcap", Chunk("zstd", gib_frame, 0, 0, 0, declared))
    run, took = judged(path)
    assert took < 1.0
    assert run.verdict == "FAIL" and any(f.rule == "TRC-001" and "more than the 67108864" in (f.observed or "")
                                         for f in run.findings), [(f.rule, f.observed) for f in run.findings]


def test_a_zstd_frame_that_says_more_than_its_chunk_declares_is_refused_before_inflating(tmp_path, gib_frame):
    path = mcap_with(tmp_path, "lies.mcap", Chunk("zstd", gib_frame, 0, 0, 0, 1024))
    run, took = judged(path)
    assert took < 1.0
    assert any("frame says 1073741824 bytes" in (f.observed or "") for f in run.findings)


def test_an_lz4_chunk_that_inflates_past_its_declared_size_stops_there(tmp_path):
    bomb = lz4.frame.compress(b"\0" * (64 << 20))
    path = mcap_with(tmp_path, "lz4.mcap", Chunk("lz4", bomb, 0, 0, 0, 4096))
    run, took = judged(path)
    assert took < 1.0
    assert any("inflates past the 4096 bytes" in (f.observed or "") for f in run.findings)


def test_garbage_after_the_magic_is_refused_at_its_first_byte(tmp_path):
    path = tmp_path / "zeros.mcap"
    good = mcap_with(tmp_path, "head.mcap", footer=False).read_bytes()
    with open(path, "wb") as f:
        f.write(good)
        f.write(b"\0" * (100 << 20))                 # 100 MB of zeros: 56 s record by record before
    run, took = judged(path)
    assert took < 2.0 and run.truncated
