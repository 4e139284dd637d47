"""The wire: what crosses between hosts. The key table (``keys``), the CDR codec with the project's
``lagr_msgs`` types (``messages``, ``msgs/``), images, poses and CAN frames as messages, the hosts' status
schema, and the plausibility checks every received message passes (``validate``)."""
