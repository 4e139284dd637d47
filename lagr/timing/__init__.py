"""Time: the clock every host reads (system or simulated, rate loops, lock-step, budgets) and the agreement
of the computers' clocks with the low-level host's (``time_sync``)."""
