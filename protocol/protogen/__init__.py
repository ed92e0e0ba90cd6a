"""The protocol generator: schema loading and validation, the reference wire encoder, and one
emitter per generated file (Python module, C++ header, test vectors, README tables)."""
