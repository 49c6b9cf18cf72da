#!/usr/bin/env python3
"""Regenerate the golden traces in traces/: NAME.mcap, NAME.expected.json and README.md.

Every trace comes from a recipe in ``arcsmm.traces.golden_cases`` with fixed log times; the
expected findings are what ``arcsmm check`` reports today, so review the diff of the JSON files
after a change to the checker: the tests compare findings (messages), never bytes.
Usage: python scripts/make_golden_traces.py [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from arcsmm.conformance.report.checking import check_trace
from arcsmm.traces.golden_cases import CASES, build_case

ROOT = Path(__file__).resolve().parent.parent


def expected_document(name: str, path: Path) -> dict:
    run = check_trace(path, name=f"{name}.mcap").run
    return {"trace": f"{name}.mcap", "verdict": run.verdict, "truncated": run.truncated, "frames": run.frames,
            "findings": [f.to_dict() for f in run.findings]}


def readme(rows: list[tuple[str, str, str, str]]) -> str:
    lines = [
        "# Golden traces",
        "",
        "Small synthetic traces (source `synthetic`, fixed log times, responses from the reference vision",
        "system on the `certification` scene unless a case dictates one) and the findings `arcsmm check`",
        "must report for each (`NAME.expected.json`). Regenerate with `python scripts/make_golden_traces.py`;",
        "`tests/check/test_golden_traces.py` compares findings, not bytes. Clean traces marked *scene* carry a",
        "`scene.json` attachment, so STS-004 / VAL-005 are judged against the reference model.",
        "",
        "| file | rule | verdict | what it demonstrates |",
        "|---|---|---|---|",
    ]
    lines += [f"| `{name}.mcap` | {rule} | {verdict} | {note} |" for name, rule, verdict, note in rows]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "traces")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, golden in CASES.items():
        path = args.out / f"{name}.mcap"
        build_case(golden, path)
        document = expected_document(name, path)
        (args.out / f"{name}.expected.json").write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
        note = golden.note + (" (*scene*)" if golden.attach_scene else "")
        rows.append((name, golden.rule or "clean", document["verdict"], note.replace("|", "\\|")))
    (args.out / "README.md").write_text(readme(rows), encoding="utf-8")
    print(f"wrote {len(rows)} golden traces to {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
