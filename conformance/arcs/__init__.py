"""arcsmm.conformance.arcs."""
