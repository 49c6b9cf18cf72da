"""arcsmm.conformance.certify.vision."""
