"""Tests of arcs/ (the simulated ARCS controller)."""
