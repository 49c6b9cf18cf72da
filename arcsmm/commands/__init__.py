"""One module per command (docs/contracts.md): parse its arguments, call the engine, print, return the exit status.

``arcsmm/cli.py`` imports only the module of the command asked for.
"""
