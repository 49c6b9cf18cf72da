"""arcsmm.commands."""
