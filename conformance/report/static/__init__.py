"""The HTML reports' stylesheets and scripts, shipped as package data and inlined into each page.

``report.css`` / ``report.js`` belong to ``check --html`` (``report/html.py``), ``certification.css`` /
``certification.js`` to the certification matrix (``report/certification.py``). They are plain files
so an editor and a linter can read them; the pages stay self-contained because the text is inlined.
"""
from __future__ import annotations

from functools import cache
from importlib import resources


@cache
def text(name: str) -> str:
    """The file ``name`` of this folder as text (read once per process)."""
    return resources.files(__name__).joinpath(name).read_text("utf-8")
