"""arcsmm.conformance.certify."""
