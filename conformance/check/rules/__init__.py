"""arcsmm.conformance.check.rules."""
