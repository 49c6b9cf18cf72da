"""Tests of arcsmm/commands/ (commands end to end)."""
