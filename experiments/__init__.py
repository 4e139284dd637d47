"""The paper's experiments and the project's own scenario suites."""
