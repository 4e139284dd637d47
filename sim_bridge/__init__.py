"""The vehicle itself: pymunk physics, cameras, the vehicle's CAN side, the clock."""
