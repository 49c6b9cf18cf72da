"""What checking yields, in every form (docs/contracts.md's report contract).

checking       check one trace file into a report ``Run``
formats        ``Run`` / ``Report`` and their text, JSON and JUnit writers
html           the HTML sequence-chart report
annotate       findings written back into a copy of the trace
certification  certification tables, matrices and their HTML
"""
