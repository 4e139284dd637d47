"""The shared library of the LAGR stack: keys, messages, sessions, clock, host
lifecycle and robot model. It imports no host."""

__version__ = "0.1.0"
