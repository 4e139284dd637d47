"""The LAGR low-level computer: CAN driver, pose, watchdog, bumper reflex, hazards."""
