"""The rule checker, pure (docs/architecture.md): records in, findings out (docs/spec/rules.md).

engine            ``Checker``: pairs requests and responses, calls the rules in precedence order
context           ``RuleContext`` and ``Exchange``: what every rule reads, and how it reports
findings          ``Finding`` and verdicts
observed_vision   the vision system's state as the trace shows it
observed_program  the robot program's mm_* calls and stored results
reference_replay  the reference vision system replayed along the trace (STS-004, VAL-005)
rules/            the rule catalogue and one module per rule group
"""
