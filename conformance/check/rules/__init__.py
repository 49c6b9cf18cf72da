"""The rules of docs/spec/rules.md: the catalogue and one module per group.

catalog   IDs, titles, levels and sides of every rule (one source for checker and reports)
framing   FRM-*: frames, echoes, pairing, parsing
status    STS-*: status codes and how the program handles them
index     IDX-*: index semantics of batches and stores
values    VAL-*: values and units
sequence  SEQ-*: command ordering
trace     TRC-*: the trace file itself
"""
