"""The host framework: a host's lifecycle (``host``), its Zenoh session, signals, real-time and CPU-latency
settings, thread pools, and the command-line and YAML readers that refuse bad input in one line."""
