"""arcsmm.conformance.capture."""
