"""A python-can interface that carries CAN frames over Zenoh.

Registered as the ``zenoh`` interface (entry point group ``can.interface``),
so ``can.Bus(interface="zenoh", channel="vehicle")`` works in any process or
host on the Zenoh network, and so do python-can's own tools::

    python -m can.logger -i zenoh -c vehicle --connect=tcp/127.0.0.1:7447
    python -m can.player -i zenoh -c vehicle trace.asc

Frames travel as ``lagr_msgs/CanFrame`` (``can_msgs/Frame`` layout, its CDR
packed by :mod:`lagr.wire.can_cdr`) on ``<ns>/can/<channel>``, CAN FD frames (up
to 64 bytes, bit-rate switch, error state indicator) as ``lagr_msgs/CanFdFrame``;
:meth:`ZenohBus.send_batch` puts the frames of one bus cycle into one
``lagr_msgs/CanFrameBatch`` sample on the same key (the simulator sends its
eight 50 Hz feedback frames so: a receiver in Python pays for each Zenoh
sample far more than for a frame in it). Receivers take both and hand batched
frames on one by one, in order. It stands in for a kernel ``vcan`` (not
available here) and for python-can's ``udp_multicast`` (multicast is not
allowed); on a robot the same host code runs on ``socketcan``.

Options (keyword arguments or a python-can config file): ``ns`` (default
``$LAGR_NS`` or ``lagr``), ``connect`` (comma-separated Zenoh endpoints,
default ``$LAGR_ZENOH_CONNECT`` or ``tcp/127.0.0.1:7447``), ``session`` (an
open Zenoh session to share, so frames keep their order with the host's
other traffic; buses that share one without ``receive_own_messages`` do not
hear each other), ``receive_own_messages``, ``can_filters``, ``polled``.

Received frames wait in a queue for ``recv`` by default: Zenoh runs a Python
callback for every sample as it arrives. A ``polled`` bus is for a reader that
takes what came at a rate of its own (the low-level host, once per 50 Hz
cycle): its samples wait in Zenoh's own ring of the newest
``POLLED_RING_SAMPLES``, and no Python runs until the reader asks
(:meth:`ZenohBus.drain`, or ``recv``, which then looks every
``POLL_INTERVAL_S`` while it waits) — a Python wake-up per cycle instead of one
more per sample. A ring that overflows drops its oldest samples uncounted; the
rolling counters of the frames in them tell the reader.
"""

from __future__ import annotations

import os
import queue
import threading
import time
import uuid
from collections import deque
from typing import Any

import can
import zenoh

from lagr.hosting.session import DEFAULT_ROUTER, in_arrival_order, open_client
from lagr.vehicle.can_members import ChannelMembership
from lagr.wire import can_cdr, messages
from lagr.wire.can_cdr import BATCH_TYPE, FD_FRAME_TYPE, FRAME_TYPE
from lagr.wire.keys import Keys

_BATCH_ENCODING = messages.encoding_for(BATCH_TYPE)
_FRAME_ENCODING = messages.encoding_for(FRAME_TYPE)
_FD_ENCODING = messages.encoding_for(FD_FRAME_TYPE)
_QUEUE_LIMIT = 10_000
POLLED_RING_SAMPLES = 1000  # 20 s of the simulator's bus cycles
POLL_INTERVAL_S = 0.005  # how often a polled bus's blocking recv looks


def _flag(name: str, value: Any) -> bool:
    """A boolean option; python-can config files and environments give strings."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("1", "true", "yes", "on"):
            return True
        if text in ("0", "false", "no", "off", ""):
            return False
        raise can.CanInitializationError(f"zenoh bus option {name}={value!r}: expected true or false")
    return bool(value)


class ZenohBus(can.BusABC):
    """python-can bus over Zenoh (see the module docstring)."""

    def __init__(
        self,
        channel: Any = "vehicle",
        can_filters: can.typechecking.CanFilters | None = None,
        receive_own_messages: bool = False,
        polled: bool = False,
        ns: str | None = None,
        connect: str | list[str] | None = None,
        session: zenoh.Session | None = None,
        connect_timeout: float = 10.0,
        **kwargs: Any,
    ) -> None:
        self.channel = str(channel or "vehicle")
        self._keys = Keys.resolve(ns)
        self.key = self._keys.can(self.channel)
        self.receive_own_messages = _flag("receive_own_messages", receive_own_messages)
        self.polled = _flag("polled", polled)
        self._id = uuid.uuid4().bytes
        self._queue: queue.Queue[can.Message] = queue.Queue(maxsize=_QUEUE_LIMIT)
        self.dropped = 0
        self.malformed = 0
        self._listeners: list = []
        self._pending: deque[can.Message] = deque()  # a polled bus: frames of samples taken, not yet read
        self._owns_session = session is None
        if session is None:
            endpoints = connect or os.environ.get("LAGR_ZENOH_CONNECT") or DEFAULT_ROUTER
            if isinstance(endpoints, str):
                endpoints = [e.strip() for e in endpoints.split(",") if e.strip()]
            try:
                session = open_client(endpoints, float(connect_timeout))
            except Exception as exc:
                raise can.CanInitializationError(str(exc)) from None
        self._session = session
        # send() may run on any thread (the low-level host's loop and its CAN
        # callbacks) while shutdown() undeclares: the lock keeps them apart.
        self._send_lock = threading.Lock()
        # built once: a sender at 50 Hz should not make them for every frame
        self._frame_encoding = zenoh.Encoding(_FRAME_ENCODING)
        self._batch_encoding = zenoh.Encoding(_BATCH_ENCODING)
        self._fd_encoding = zenoh.Encoding(_FD_ENCODING)
        self._publisher = session.declare_publisher(self.key, encoding=self._frame_encoding)
        # A bus that does not want its own frames back need not be sent them: Zenoh would deliver
        # each to this session's subscriber only to be dropped here, at a receiver's full cost
        # per sample. (So two such buses sharing one session do not hear each other; give each
        # its own session, as ``connect=`` does.)
        origin = zenoh.Locality.ANY if self.receive_own_messages else zenoh.Locality.REMOTE
        handler = zenoh.handlers.RingChannel(POLLED_RING_SAMPLES) if self.polled else in_arrival_order(self._on_sample)
        self._subscriber = session.declare_subscriber(self.key, handler, allowed_origin=origin)
        # Only once every bus already on the channel knows this subscriber: a frame sent after
        # can.Bus() returned is never lost to it, as on a wire (lagr.vehicle.can_members).
        self._membership = ChannelMembership(session, self._keys, self.channel, self._id.hex())
        self._membership.join()
        self.channel_info = f"Zenoh CAN on {self.key}"
        super().__init__(channel=self.channel, can_filters=can_filters, **kwargs)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        for frame in self._frames(sample):
            self._deliver(frame)

    def _frames(self, sample: zenoh.Sample) -> list[can.Message]:
        """The frames a sample carries, in order; none for our own (unless wanted) or a malformed one."""
        attachment = sample.attachment
        own = attachment is not None and attachment.to_bytes() == self._id
        if own and not self.receive_own_messages:
            return []
        encoding = str(sample.encoding)
        try:
            if encoding == _FD_ENCODING:
                return [can_cdr.decode_fd_frame(sample.payload.to_bytes(), self.channel, is_rx=not own)]
            if encoding != _BATCH_ENCODING and encoding != _FRAME_ENCODING:
                raise messages.DecodeError(f"expected a CAN frame or batch, sample is encoded as {encoding!r}")
            return can_cdr.decode_frames(sample.payload.to_bytes(), encoding == _BATCH_ENCODING, self.channel,
                                         is_rx=not own)
        except messages.DecodeError:
            self.malformed += 1
            return []

    def _deliver(self, frame: can.Message) -> None:
        if self._listeners:
            if self._matches_filters(frame):
                for listener in self._listeners:
                    listener(frame)
            return
        try:
            self._queue.put_nowait(frame)
        except queue.Full:
            self.dropped += 1

    def add_listener(self, callback) -> None:
        """Deliver every frame to ``callback(frame)`` as it arrives, instead of queueing it for ``recv``.

        Saves a thread hand-off per frame for a reader that reacts to every frame;
        ``recv`` then returns nothing. Not on a ``polled`` bus, whose frames wait until asked for.
        """
        if self.polled:
            raise can.CanOperationError("a polled zenoh bus delivers frames when asked (drain, recv), not to listeners")
        self._listeners.append(callback)

    def drain(self) -> list[can.Message]:
        """Every frame received and not yet read, in order, without waiting (the filters apply).

        Not part of python-can's bus API (a reader on another bus calls ``recv(0)``
        until it returns None): one call for a cycle's frames, no ``recv`` per frame.
        """
        if self.polled:
            self._take_samples()
            frames = list(self._pending)
            self._pending.clear()
        else:
            frames = []
            try:
                while True:
                    frames.append(self._queue.get_nowait())
            except queue.Empty:
                pass
        if self._filters is None:
            return frames
        return [frame for frame in frames if self._matches_filters(frame)]

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if self.polled:
            return self._recv_polled(timeout), False
        try:
            return self._queue.get(timeout=timeout) if timeout != 0 else self._queue.get_nowait(), False
        except queue.Empty:
            return None, False

    def _take_samples(self) -> None:
        """Move every sample waiting in Zenoh's ring into ``_pending``, as frames (a polled bus)."""
        while not self._is_shutdown and (sample := self._subscriber.try_recv()) is not None:
            self._pending.extend(self._frames(sample))

    def _recv_polled(self, timeout: float | None) -> can.Message | None:
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            if not self._pending:
                self._take_samples()
            if self._pending:
                return self._pending.popleft()
            if self._is_shutdown or (deadline is not None and time.monotonic() >= deadline):
                return None
            # Zenoh's ring has no wait with a timeout: a blocking reader of a polled bus looks again
            left = POLL_INTERVAL_S if deadline is None else deadline - time.monotonic()
            time.sleep(min(POLL_INTERVAL_S, max(0.0, left)))

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if msg.is_fd:
            try:
                payload = can_cdr.encode_fd_frame(msg)
            except ValueError as exc:
                raise can.CanOperationError(str(exc)) from None
            self._put(payload, self._fd_encoding)
            return
        self._check(msg)
        self._put(can_cdr.encode_frame(msg), self._frame_encoding)

    def send_batch(self, frames: list[can.Message]) -> None:
        """Send ``frames`` as one ``CanFrameBatch`` sample (one bus cycle's frames, in order).

        Not part of python-can's bus API: a sender that may run on another bus checks
        for it (``hasattr(bus, "send_batch")``) and sends frame by frame otherwise.
        """
        if not frames:
            return
        if any(msg.is_fd for msg in frames):  # a batch carries classic frames: FD ones go one by one
            for msg in frames:
                self.send(msg)
            return
        for msg in frames:
            self._check(msg)
        self._put(can_cdr.encode_batch(frames), self._batch_encoding)

    @staticmethod
    def _check(msg: can.Message) -> None:
        if len(msg.data or b"") > 8:
            raise can.CanOperationError("a classic CAN frame carries at most 8 data bytes (send more as is_fd=True)")

    def _put(self, payload: bytes, encoding: zenoh.Encoding) -> None:
        with self._send_lock:
            if self._is_shutdown:
                raise can.CanOperationError("the zenoh CAN bus is shut down")
            self._publisher.put(payload, encoding=encoding, attachment=self._id)

    def shutdown(self) -> None:
        with self._send_lock:
            if self._is_shutdown:
                return
            super().shutdown()
        self._membership.close()
        self._subscriber.undeclare()
        self._publisher.undeclare()
        if self._owns_session:
            self._session.close()

    @staticmethod
    def _detect_available_configs() -> list[dict]:
        return [{"interface": "zenoh", "channel": "vehicle"}]
