"""Tests of trace/."""
