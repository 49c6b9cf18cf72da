"""Errors the command line turns into exit statuses (DESIGN.md: 2 bad input, 3 internal).

A command raises :class:`UsageError` for anything the user can fix; ``cli.main`` prints
it as one line and exits 2. Library modules raise their own typed errors, which ``cli``
maps here; nothing in this module does I/O.
"""
from __future__ import annotations

EXIT_OK = 0
EXIT_FINDINGS = 1
EXIT_USAGE = 2
EXIT_INTERNAL = 3


class UsageError(Exception):
    """Bad input or usage: one line for the user, exit status 2."""
