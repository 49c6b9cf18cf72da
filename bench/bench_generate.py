"""The generator against bare Jinja: 1,000 job specs validated and rendered, lint timed on its own.

    python bench/bench_generate.py [--specs N] [--smoke] [--json PATH]

The specs are the seven examples of generator/examples/ under 1,000 names (each one a distinct
program). Measured: what `arcsmm generate` does per spec, read the YAML text, validate it (schema and
cross-checks) and render the program (``parse_jobspec`` + ``render_program``). Baseline, in the same
run and interleaved: the same templates rendered by a bare ``jinja2.Environment`` (same files and
delimiters, templates compiled once) from a context built beforehand, the least any generator
must do. Target (issue 11): <= 2x. Lint (``lint_source``, luacheck and the API check) is reported
per program on its own, against the render of the same programs.
"""
from __future__ import annotations

import sys
from importlib import resources

import jinja2

from benchlib import arguments, figure, finish, interleaved, median_time

from arcsmm.generator import render
from arcsmm.generator.jobspec import parse_jobspec
from arcsmm.generator.lint import lint_source


def example_texts() -> list[tuple[str, str]]:
    folder = resources.files("arcsmm.generator") / "examples"
    return sorted((entry.name, entry.read_text("utf-8")) for entry in folder.iterdir() if entry.name.endswith(".yaml"))


def spec_texts(count: int) -> list[str]:
    examples = example_texts()
    texts = []
    for i in range(count):
        name, text = examples[i % len(examples)]
        original = next(line for line in text.splitlines() if line.startswith("name:"))
        texts.append(text.replace(original, f"name: {original.split(':', 1)[1].strip()}_{i:04d}", 1))
    return texts


def bare_environment() -> jinja2.Environment:
    """The templates under a plain Environment: the same options, none of the project's code."""
    ours = render.environment()
    env = jinja2.Environment(loader=ours.loader, block_start_string="<%", block_end_string="%>",
                             variable_start_string="<@", variable_end_string="@>", comment_start_string="<%#",
                             comment_end_string="#%>", undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True, autoescape=False)
    env.filters.update(ours.filters)
    return env


def main() -> int:
    parser = arguments(__doc__.splitlines()[0])
    parser.add_argument("--specs", type=int, help="job specs (default 1,000; --smoke 20)")
    args = parser.parse_args()
    count = args.specs or (20 if args.smoke else 1000)
    texts = spec_texts(count)
    specs = [parse_jobspec(text, "yaml", f"spec{i}") for i, text in enumerate(texts)]
    env = bare_environment()
    jobs = [(env.get_template(f"{spec.kind}.j2"), render._context(spec, "embed")) for spec in specs]  # noqa: SLF001
    programs = [render.render_program(spec) for spec in specs]
    assert [template.render(**context) for template, context in jobs] == programs   # the same bytes

    def generate() -> None:
        for i, text in enumerate(texts):
            render.render_program(parse_jobspec(text, "yaml", f"spec{i}"))

    def bare() -> None:
        for template, context in jobs:
            template.render(**context)

    def validate() -> None:
        for i, text in enumerate(texts):
            parse_jobspec(text, "yaml", f"spec{i}")

    times = interleaved({"bare": bare, "generate": generate, "validate": validate}, repeats=3 if args.smoke else 5)
    lint_sample = programs[:1 if args.smoke else 14]    # 14: two of every kind; lint runs luacheck per program
    lint = median_time(lambda: [lint_source(p, f"p{i}.lua") for i, p in enumerate(lint_sample)],
                       repeats=1 if args.smoke else 5)
    render_sample = median_time(lambda: [template.render(**context) for template, context in jobs[:len(lint_sample)]])
    figures = [
        figure(f"generate {count:,} specs (validate + render)", times["generate"], "s", times["bare"], "<= 2"),
        figure("  of which validation", times["validate"], "s", times["bare"]),
        figure("lint per program (reported alone)", lint / len(lint_sample) * 1e3, "ms",
               render_sample / len(lint_sample) * 1e3),
    ]
    finish(figures, args, f"{count:,} specs from {len(example_texts())} examples; baseline = bare Jinja render "
                          "of the same templates from a prepared context (same run, interleaved)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
