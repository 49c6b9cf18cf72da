"""What checking yields, in every form (docs/contracts.md's report contract).

checking       check one trace file into a report ``Run``
formats        ``Run`` / ``Report`` and their text, JSON and JUnit writers
html           the HTML sequence-chart report
program_text   a robot program event as the HTML report's robot lane shows it
static         the HTML reports' CSS and JS (package data, inlined into each page)
annotate       findings written back into a copy of the trace
certification  certification tables, matrices and their HTML
terminal       rich consoles: coloured and terminal-wide on a terminal, plain in a pipe or a file
"""
