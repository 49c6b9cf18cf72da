"""arcsmm.conformance.replay."""
