"""arcsmm.conformance.certify.library."""
