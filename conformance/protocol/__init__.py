"""arcsmm.conformance.protocol."""
