"""Benchmarks behind ``lagr bench``: each module measures figures for the table."""
