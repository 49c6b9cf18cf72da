"""arcsmm.conformance.net."""
