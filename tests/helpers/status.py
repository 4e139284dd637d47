"""Reading a host's status sample in tests."""

from __future__ import annotations

from lagr import messages


def status_values(sample) -> dict[str, str]:
    """The key/values of a host's DiagnosticArray status sample."""
    msg = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), "diagnostic_msgs/msg/DiagnosticArray")
    return {kv.key: kv.value for kv in msg.status[0].values}
