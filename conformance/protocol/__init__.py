"""The interface's vocabulary, pure (docs/architecture.md: no I/O, imports nothing of arcsmm).

catalog       commands, their request/response layouts, success codes and profiles (one source)
messages      typed requests and responses
codec         parse and format frames by the catalogue's layouts; ``Framer`` for live streams
numbers       the interface's number syntax (tolerant parsing, strict formatting)
status        status codes and their meanings
poses         pose conventions and conversions (scipy, loaded on first use)
framing       ``FrameSplitter`` (a recorded byte stream into frames, losing no byte), ``show_frame``
              (the one way a frame is written in findings and reports), ``FrameSink``
clock         the wall clock and the simulated one every simulator reads
bounded_data  YAML / JSON documents read within limits
document_schema the schema validator of those documents: strict integers, a compiled check first
library_calls the mm_* library's function families; a ``call`` event resolved (aliases, dispatchers)
schema_errors one formatter of what is wrong in a job spec or a scene, with positions and "did you mean"
"""
