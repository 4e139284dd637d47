"""The shared library of the LAGR stack, by concern: ``wire`` (keys, messages, status), ``timing`` (the clock
and the computers' clock agreement), ``vehicle`` (profiles, CAN protocols, GPS) and ``hosting`` (the host
lifecycle, sessions, options). It imports no host."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("lagr-cdmp")  # pyproject.toml's, the one place it is written
except PackageNotFoundError:  # a checkout on sys.path that was never installed
    __version__ = "unknown"
