"""tests/support/network.py: a registry out of reach skips a network test; any other failure does not."""
from __future__ import annotations

import pytest

from .support.network import skip_if_offline


@pytest.mark.parametrize("output", [
    "ERROR: Could not find a version that satisfies the requirement setuptools>=69 (from versions: none)",
    "pip._vendor.urllib3.exceptions.NewConnectionError: Failed to establish a new connection",
    "npm ERR! code EAI_AGAIN\nnpm ERR! request to the registry failed",
    "socket.gaierror: [Errno -3] Temporary failure in name resolution",
])
def test_an_unreachable_registry_skips_with_the_reason(output):
    with pytest.raises(pytest.skip.Exception, match="out of reach"):
        skip_if_offline(output, "the step")


@pytest.mark.parametrize("output", ["error: invalid command 'bdist_wheel'", "SyntaxError: invalid syntax", ""])
def test_any_other_failure_is_left_to_fail(output):
    assert skip_if_offline(output, "the step") is None
