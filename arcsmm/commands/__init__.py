"""One module per command (docs/contracts.md): parse its arguments, call the engine, print, return the exit status.

``arcsmm/cli.py`` imports only the module of the command asked for.

arguments    argument types every command shares (H:P, seconds, counts, profiles, --jobs)
check        arcsmm check          certify      arcsmm certify        record   arcsmm record
replay       arcsmm replay         serve        arcsmm serve          demo     arcsmm demo
run          arcsmm run            program_log  run's live program log
job_scene    the scene run derives from a job's project IDs
generate     arcsmm generate and arcsmm lint
import_pcap  arcsmm import-pcap    info         arcsmm info           schema   arcsmm schema
completion   arcsmm completion (scripts generated from the parser)
deploy       arcsmm deploy         controller   arcsmm controller (the script protocol's two ends)
"""
