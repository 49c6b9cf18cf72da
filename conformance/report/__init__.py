"""arcsmm.conformance.report."""
