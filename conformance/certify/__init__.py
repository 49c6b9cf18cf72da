"""Certification (docs/certification.md): the case catalogue and its runner for both sides.

catalog   the cases (conformance/data/cert_cases_*.yaml) and their selection
cases     the loop over cases and one report ``Run`` per case
vision/   certify a vision system build over TCP (run, wire, judge)
library/  certify an mm_* library in the simulated controller (run, steps, peer, judge, expect, checker)
"""
