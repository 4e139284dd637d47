"""The LAGR planning computer: mapper, planner, arbiter and feedback."""
