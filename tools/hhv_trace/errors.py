# The one exception hhv-trace raises for input it cannot use (missing file, unknown format, no DBC).
# The CLI prints its message as one line on stderr and exits with status 2.


class TraceError(Exception):
    """Input hhv-trace cannot use; str(exc) says what, where and what to do."""
