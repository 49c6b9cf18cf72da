"""The simulated Mech-Mind vision system, pure (docs/architecture.md): given a scene and a clock,
it answers requests; ``net/server.py`` puts it on a socket, ``check/reference_replay.py`` replays it.

state   the state tables (vision cycles, Viz runs) both the model and the checker drive
system  ``VisionSystem``: a typed request in, a typed response out
scene   parse and validate scenes (the built-in ones are package data); ``scene_files.py`` reads files
faults  fault injection for certification's misbehaving peers
"""
