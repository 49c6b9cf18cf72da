"""Plant classic mutations in the checker and the protocol core, one at a time, and see which the
tests kill (issue 21: a mutant that survives is a bug the suite would not notice).

    python scripts/mutate.py [--paths conformance/check conformance/protocol] [--limit N] [--seed S]
    python scripts/mutate.py --at conformance/protocol/framing.py:84:43     # one place again
                             [--tests tests/check tests/protocol] [--write MUTATION.md]

Mutations, each at one token of the source (formatting and comments kept):
- comparison operators: < <= > >= == != swapped for their neighbour (< for <=, == for !=, ...);
- off by one: a number literal n becomes n + 1 (integers, 0 and 1 too, and plain decimals: 360.0);
- constants: True and False swapped (which also turns a "return True" into "return False").

For each mutant the file is rewritten, the tests run in a fresh process (-x: the first failure
kills it), and the file is put back whatever happens (also on Ctrl-C or a SIGTERM; a file that
already differs from the last commit, as one left by a run killed outright would, is refused).
A mutant whose test run takes longer than --timeout counts as killed (it made the code hang). Not part of CI: a full run
takes a long time; --limit and --seed take a reproducible random sample.
Results: docs/MUTATION.md.
"""
from __future__ import annotations

import argparse
import io
import os
import random
import signal
import subprocess
import sys
import time
import tokenize
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SWAPS = {"<": "<=", "<=": "<", ">": ">=", ">=": ">", "==": "!=", "!=": "=="}


@dataclass(frozen=True)
class Mutant:
    path: Path
    row: int              # 1-based line
    col: int              # 0-based column of the token
    old: str
    new: str

    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.row}:{self.col + 1}"

    def apply(self, source: str) -> str:
        lines = source.splitlines(keepends=True)
        line = lines[self.row - 1]
        assert line[self.col:self.col + len(self.old)] == self.old, (self, line)
        lines[self.row - 1] = line[:self.col] + self.new + line[self.col + len(self.old):]
        return "".join(lines)


def _is_decimal(text: str) -> bool:
    """A float literal written plainly (360.0, 0.5): the kind a limit is written in."""
    head, dot, tail = text.partition(".")
    return bool(dot) and head.isdigit() and (tail == "" or tail.isdigit())


def mutants_of(path: Path) -> list[Mutant]:
    """Every mutation site of one file, in source order (docstrings and comments are no tokens
    of these kinds; an integer inside a string is a STRING token and left alone)."""
    out = []
    source = path.read_text(encoding="utf-8")
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        row, col = tok.start
        if tok.type == tokenize.OP and tok.string in SWAPS:
            out.append(Mutant(path, row, col, tok.string, SWAPS[tok.string]))
        elif tok.type == tokenize.NUMBER and tok.string.isdigit():
            out.append(Mutant(path, row, col, tok.string, str(int(tok.string) + 1)))
        elif tok.type == tokenize.NUMBER and _is_decimal(tok.string):
            out.append(Mutant(path, row, col, tok.string, repr(float(tok.string) + 1)))
        elif tok.type == tokenize.NAME and tok.string in ("True", "False"):
            out.append(Mutant(path, row, col, tok.string, "False" if tok.string == "True" else "True"))
    return out


def killed(mutant: Mutant, tests: list[str], timeout: float) -> bool:
    original = mutant.path.read_text(encoding="utf-8")
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    try:
        mutant.path.write_text(mutant.apply(original), encoding="utf-8")
        try:
            proc = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:randomly",
                                   "-p", "no:cacheprovider", *tests], cwd=ROOT, env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=timeout)
        except subprocess.TimeoutExpired:
            return True
        return proc.returncode != 0
    finally:
        mutant.path.write_text(original, encoding="utf-8")
        os.utime(mutant.path)        # a fresh mtime: no bytecode of the mutant is ever taken for it


def _interrupted(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(signal.Signals(signum).name)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--paths", nargs="+", default=["conformance/check", "conformance/protocol"],
                        help="folders or files to mutate (default: the checker and the protocol core)")
    parser.add_argument("--tests", nargs="+", default=["tests/check", "tests/protocol"],
                        help="the tests that must kill each mutant (default: tests/check tests/protocol)")
    parser.add_argument("--limit", type=int, help="mutants to try, a random sample (default: all)")
    parser.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per test run (default 300)")
    parser.add_argument("--write", metavar="FILE", help="also write the survivors and the score to FILE")
    parser.add_argument("--at", metavar="FILE:LINE:COL", action="append", default=[],
                        help="only the mutants at this place, as a run prints it (repeatable): plant a "
                             "survivor again once a test for it is written")
    args = parser.parse_args()
    files = []
    for given in args.paths:
        path = (ROOT / given).resolve()
        if not path.exists():
            parser.error(f"{given}: not found")
        files.extend(sorted(path.rglob("*.py")) if path.is_dir() else [path])
    changed = subprocess.run(["git", "diff", "--name-only", "HEAD", "--", *map(str, files)], cwd=ROOT,
                             capture_output=True, text=True).stdout.split()
    if changed:
        # A run killed outright (SIGKILL, a power cut) cannot put its file back: the mutant would
        # then sit under every later mutant, and "killed" would mean nothing.
        parser.error(f"{', '.join(changed)}: differs from the last commit (a mutant left by a killed run?); "
                     "commit or restore it first (git checkout -- FILE)")
    # SIGTERM (kill, a closed terminal) puts the file back as Ctrl-C does: the finally in killed().
    signal.signal(signal.SIGTERM, _interrupted)
    signal.signal(signal.SIGHUP, _interrupted)
    everything = [m for f in files for m in mutants_of(f)]
    if args.at:
        everything = [m for m in everything if m.where() in args.at]
        if not everything:
            parser.error(f"no mutant at {', '.join(args.at)} (the place as a run prints it, FILE:LINE:COL)")
    chosen = everything if args.limit is None else random.Random(args.seed).sample(
        everything, min(args.limit, len(everything)))
    chosen.sort(key=lambda m: (str(m.path), m.row, m.col))
    print(f"{len(chosen)} of {len(everything)} mutants in {len(files)} files; tests: {' '.join(args.tests)}",
          flush=True)
    survivors = []
    started = time.monotonic()
    for number, mutant in enumerate(chosen, 1):
        try:
            dead = killed(mutant, args.tests, args.timeout)
        except KeyboardInterrupt as stop:
            print(f"stopped ({stop or 'Ctrl-C'}) at {mutant.where()}, after {number - 1} of {len(chosen)} "
                  "mutants; the file is as it was", file=sys.stderr)
            return 130
        if not dead:
            survivors.append(mutant)
        print(f"[{number}/{len(chosen)}] {'killed  ' if dead else 'SURVIVED'} {mutant.where()}  "
              f"{mutant.old} -> {mutant.new}", flush=True)
    score = (len(chosen) - len(survivors)) / len(chosen) if chosen else 1.0
    summary = (f"{len(chosen) - len(survivors)} of {len(chosen)} mutants killed ({score:.0%}) in "
               f"{time.monotonic() - started:.0f} s")
    print(summary)
    if args.write:
        lines = [f"- `{m.where()}` `{m.old}` -> `{m.new}`: " for m in survivors]
        Path(args.write).write_text(
            f"command: `python scripts/mutate.py {' '.join(sys.argv[1:])}`\n\n{summary}\n\nsurvivors:\n"
            + "\n".join(lines) + "\n", encoding="utf-8")
    return 0 if not survivors else 1


if __name__ == "__main__":
    sys.exit(main())
