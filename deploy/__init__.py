"""Composition of the robot: Zenoh configs, the router, and the ``lagr`` command.

This package may import the shared library and every host; nothing imports it.
"""
