"""Replaying a trace against a live peer (docs/replay.md).

session  one replay: play, write the new trace, check it, compare
script   a trace read as what to send and what to expect
against  play the robot's side against a vision system
player   serve the vision system's side to a robot
compare  which rule a difference between recorded and new responses falls under
"""
