"""Traces (docs/spec/trace-format.md): the format, its records, and the MCAP files that hold them.

format     topics, schemas, metadata keys (constants; pure)
records    one record per message, what the checker judges (pure)
reader     an MCAP file -> records in file order, damaged files salvaged
writer     records -> an MCAP file, flushed so a killed recorder loses little
split      a recording split into a series of files by size or period
series     a split recording's parts read back as one recording (check --series)
synthetic  traces made without a socket (golden traces, tests, benchmarks)
info       the summary ``arcsmm info`` prints
views      foxglove.Log / PoseInFrame / PosesInFrame messages (Foxglove's JSON encoding)
program_views  ``ViewChannels``: a writer wrapped to add the viewing channels from program events
foxglove/  Foxglove's published JSON schemas, verbatim (package data)
"""
