"""arcsmm.conformance.trace."""
