"""tvc-gym: a testbed for thrust-vector-controlled aerial vehicles."""

__version__ = "0.1.0"
