"""A Zenoh CAN bus returns from opening only when every bus already on its channel will send to it.

On a wire, a node that is connected hears every frame sent after; on Zenoh a
new subscriber takes a moment to reach the router and, from there, the
sessions that publish (each publisher sends only where it knows a subscriber
is), and a frame sent meanwhile is lost to it: python-can's back-to-back
tests lost the first frame after two buses opened in a quarter to three
quarters of tries. So each bus, once its frame subscriber is declared:

1. declares a liveliness token ``<ns>/canbus/<channel>/<id>``, after the
   subscriber, so that every session that sees the token has had the
   subscriber's declaration first (one ordered link from the router);
2. asks the router for the channel's tokens: the buses already there;
3. asks each of them, on ``<ns>/canbus/<channel>/<their id>/seen/<id>``,
   to answer once it has seen this bus's token, and waits for the answers.

Each bus answers such questions from a queryable, at once if it has seen the
newcomer's token, else as soon as it does; it never blocks a Zenoh thread.
A bus that does not answer within the timeout (gone, or an older version of
this interface) is not waited for again.
"""

from __future__ import annotations

import logging
import threading

import zenoh

from lagr.wire.keys import Keys

log = logging.getLogger("lagr.vehicle.can_zenoh")
ACK_TIMEOUT_S = 2.0


class ChannelMembership:
    def __init__(self, session: zenoh.Session, keys: Keys, channel: str, member: str) -> None:
        self.session, self.keys, self.channel, self.member = session, keys, channel, member
        self._lock = threading.Lock()
        self._seen: set[str] = set()
        self._waiting: dict[str, list[zenoh.Query]] = {}
        self._tokens = session.liveliness().declare_subscriber(keys.can_members(channel), self._on_token)
        self._queryable = session.declare_queryable(keys.can_acks(channel, member), self._on_query)
        self._token = session.liveliness().declare_token(keys.can_member(channel, member))

    def join(self, timeout_s: float = ACK_TIMEOUT_S) -> int:
        """Wait until every bus already on the channel has seen this one; the number that answered."""
        others = set()
        for reply in self.session.liveliness().get(self.keys.can_members(self.channel), timeout=timeout_s):
            if reply.ok is not None:
                other = str(reply.ok.key_expr).rsplit("/", 1)[1]
                if other != self.member:
                    others.add(other)
        answers = [(other, self.session.get(self.keys.can_ack(self.channel, other, self.member), timeout=timeout_s))
                   for other in sorted(others)]  # asked all at once, then each answer awaited
        answered = 0
        for other, replies in answers:
            if any(reply.ok is not None for reply in replies):
                answered += 1
            else:
                log.debug("CAN bus %s on %s did not say it sees %s", other, self.channel, self.member)
        return answered

    def _on_token(self, sample: zenoh.Sample) -> None:
        member = str(sample.key_expr).rsplit("/", 1)[1]
        gone = sample.kind == zenoh.SampleKind.DELETE
        with self._lock:  # no Zenoh call while it is held
            if gone:
                self._seen.discard(member)
            else:
                self._seen.add(member)
            waiting = self._waiting.pop(member, [])
        for query in waiting:
            if gone:
                query.drop()
            else:
                self._answer(query)

    def _on_query(self, query: zenoh.Query) -> None:
        newcomer = str(query.key_expr).rsplit("/", 1)[1]
        with self._lock:
            if newcomer not in self._seen:
                self._waiting.setdefault(newcomer, []).append(query)  # answered when its token comes
                return
        self._answer(query)

    @staticmethod
    def _answer(query: zenoh.Query) -> None:
        try:
            query.reply(query.key_expr, b"")
        finally:
            query.drop()

    def close(self) -> None:
        # Callbacks first, so none runs while the rest goes; then what others see of this bus.
        self._tokens.undeclare()
        self._queryable.undeclare()
        self._token.undeclare()
        with self._lock:
            waiting = [q for queries in self._waiting.values() for q in queries]
            self._waiting.clear()
        for query in waiting:
            query.drop()
