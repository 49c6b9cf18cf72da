"""The protocol model, reference vision system, traces and the I/O shells around them."""
