"""arcsmm.conformance.check."""
