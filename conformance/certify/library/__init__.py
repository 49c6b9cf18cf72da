"""Certifying an mm_* library: run each case's calls in the simulated controller against a fixture peer.

run      load the library, drive each step under each controller variant
steps    a case as steps and the marks the case program logs
peer     the fixture vision system, with faults
judge    each step's result and sent frames against the case's expectations
expect   what a step must send and return
checker  the rule checker's findings, attributed to steps
"""
