"""Tests that need a package registry (``python -m build`` fetching its build backend, ``npm ci``).

They carry ``@pytest.mark.network`` and, when the registry cannot be reached, skip with the reason
instead of failing: being offline is not a defect of arcsmm. Only a failure that reads as a network
failure skips; any other failure of the same step still fails the test.
"""
from __future__ import annotations

import re

import pytest

OFFLINE = re.compile(
    r"Temporary failure in name resolution|Name or service not known|Failed to establish a new connection"
    r"|Network is unreachable|Connection refused|Connection timed out|timed out|No route to host"
    r"|ENOTFOUND|EAI_AGAIN|ECONNREFUSED|ECONNRESET|ETIMEDOUT|ENETUNREACH|network request .* failed"
    r"|Could not find a version that satisfies the requirement|No matching distribution found",
    re.IGNORECASE)


def skip_if_offline(output: str, step: str) -> None:
    """Skip the calling test when ``output`` of ``step`` shows that a registry was out of reach."""
    match = OFFLINE.search(output)
    if match:
        pytest.skip(f"{step} needs a package registry, which is out of reach here ({match.group(0)})")
