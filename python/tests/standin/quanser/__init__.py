"""A stand-in for Quanser's `quanser` package, for testing flexlink's HIL bridge where the
real one cannot be installed. Only `quanser.hardware` exists; see its docstring."""
