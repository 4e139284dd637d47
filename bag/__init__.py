"""Recording, replaying and inspecting the robot's traffic as ROS 2 MCAP.

``lagr record`` writes every message on ``<ns>/**`` to MCAP (ros2 profile:
CDR messages, ``ros2msg`` schemas, one channel per key); ``lagr replay``
publishes a recording back onto Zenoh with its timing; ``lagr bag`` has
``info``, ``recover`` and ``export-can``; ``lagr view`` forwards live
traffic to Foxglove. A tool like a host: it imports ``lagr`` only.
"""
