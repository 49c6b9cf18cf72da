"""arcsmm: ARCS programs for the Mech-Mind Standard Interface, and conformance tooling."""

__version__ = "0.1.0"
