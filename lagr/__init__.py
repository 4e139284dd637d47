"""The shared library of the LAGR stack: keys, messages, sessions, clock, host
lifecycle and robot model. It imports no host."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("lagr-cdmp")  # pyproject.toml's, the one place it is written
except PackageNotFoundError:  # a checkout on sys.path that was never installed
    __version__ = "unknown"
