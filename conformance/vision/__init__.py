"""arcsmm.conformance.vision."""
