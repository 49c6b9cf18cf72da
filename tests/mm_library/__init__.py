"""Tests of the robot-side mm_* library (templates/arcs_lua/mm_arcs.lua)."""
