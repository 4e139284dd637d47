"""One ROS 2 node on a Zenoh session, by rmw_zenoh's rules: its token, its publishers and subscriptions.

A publisher puts CDR payloads (with their encapsulation header, as every payload of ours already is) on its
topic's data key with the attachment; a subscription hands its handler every sample on its data key. Each is
announced by a liveliness token, so ``ros2 topic list`` and ``ros2 node info`` see them.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import zenoh

from ros2_bridge import wire


@dataclass(frozen=True)
class Endpoint:
    """What a publisher or subscription is: its topic (fully qualified), type and QoS."""

    topic: str
    typename: str
    qos: wire.Qos


class Ros2Publisher:
    """Puts samples on a topic with rmw_zenoh's attachment; sequence numbers start at 1."""

    def __init__(self, session: zenoh.Session, key: str, token: str, qos: wire.Qos) -> None:
        congestion = zenoh.CongestionControl.BLOCK if qos.reliable else zenoh.CongestionControl.DROP
        self._publisher = session.declare_publisher(key, congestion_control=congestion)
        self._token = session.liveliness().declare_token(token)
        self.gid = wire.gid_of(token)
        self._sequence = itertools.count(1)
        self._lock = threading.Lock()
        self.published = 0

    def put(self, payload: bytes) -> None:
        with self._lock:  # the sequence numbers in the order the samples leave
            sequence = next(self._sequence)
            self._publisher.put(payload, attachment=wire.attachment(sequence, time.time_ns(), self.gid))
            self.published += 1

    def undeclare(self) -> None:
        self._token.undeclare()
        self._publisher.undeclare()


class Ros2Node:
    """A node named ``name`` in ``namespace`` on ``domain``; entities get ids from one counter."""

    def __init__(self, session: zenoh.Session, domain: int, namespace: str, name: str) -> None:
        self.session = session
        self._ids = itertools.count(0)
        self.name = wire.NodeName(domain=domain, zid=str(session.zid()), node_id=next(self._ids),
                                  namespace=namespace, name=name)
        self._declared: list = [session.liveliness().declare_token(self.name.node_token())]

    def topic(self, name: str) -> str:
        return wire.fully_qualified(self.name.namespace, name)

    def publisher(self, endpoint: Endpoint) -> Ros2Publisher:
        token = self.name.entity_token(next(self._ids), wire.PUBLISHER, endpoint.topic, endpoint.typename,
                                       endpoint.qos)
        publisher = Ros2Publisher(self.session, wire.data_key(self.name.domain, endpoint.topic, endpoint.typename),
                                  token, endpoint.qos)
        self._declared.append(publisher)
        return publisher

    def subscription(self, endpoint: Endpoint, handler: Callable[[zenoh.Sample], None]) -> None:
        token = self.name.entity_token(next(self._ids), wire.SUBSCRIPTION, endpoint.topic, endpoint.typename,
                                       endpoint.qos)
        key = wire.data_key(self.name.domain, endpoint.topic, endpoint.typename)
        self._declared.append(self.session.declare_subscriber(key, handler))
        self._declared.append(self.session.liveliness().declare_token(token))

    def close(self) -> None:
        for entity in reversed(self._declared):
            try:
                entity.undeclare()
            except zenoh.ZError:  # the session closed first
                pass
        self._declared.clear()
