"""``lagr bag info``: what a recording holds — keys, types, counts, rates, duration."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader

from bag.mcap_io import check_magic, key_for, stream_messages


@dataclass
class KeyInfo:
    key: str
    typename: str  # "A, B" where a key carries more than one type (CAN frames and their batches)
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    size_bytes: int = 0

    def add_type(self, typename: str) -> None:
        if typename not in self.typename.split(", "):
            self.typename += ", " + typename

    @property
    def rate_hz(self) -> float:
        if self.count < 2 or self.first_ns is None or self.last_ns == self.first_ns:
            return 0.0
        return (self.count - 1) / ((self.last_ns - self.first_ns) / 1e9)


@dataclass
class BagInfo:
    path: Path
    indexed: bool
    truncated: bool = False
    keys: dict[str, KeyInfo] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    profile: str = ""

    @property
    def messages(self) -> int:
        return sum(k.count for k in self.keys.values())

    @property
    def duration_s(self) -> float:
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) / 1e9


def bag_info(path: Path) -> BagInfo:
    """Counts from the summary of an indexed file; a scan of the records otherwise."""
    check_magic(path)
    with open(path, "rb") as f:
        try:
            reader = make_reader(f)
            header = reader.get_header()
            summary = reader.get_summary()
        except McapError:
            header, summary = None, None
    if summary is not None and summary.statistics is not None:
        info = BagInfo(path, indexed=True, profile=header.profile if header else "")
        stats = summary.statistics
        info.start_ns, info.end_ns = stats.message_start_time, stats.message_end_time
        for channel_id, count in stats.channel_message_counts.items():
            channel = summary.channels[channel_id]
            schema = summary.schemas.get(channel.schema_id)
            ki = info.keys.setdefault(key_for(channel), KeyInfo(key_for(channel), schema.name if schema else "?"))
            ki.add_type(schema.name if schema else "?")
            ki.count += count
        # Per-key first/last times need a pass over message indexes; read messages once.
        firsts: dict[str, int] = {}
        lasts: dict[str, int] = defaultdict(int)
        sizes: dict[str, int] = defaultdict(int)
        with open(path, "rb") as f:
            for _, channel, message in make_reader(f).iter_messages():
                key = key_for(channel)
                firsts.setdefault(key, message.log_time)
                firsts[key] = min(firsts[key], message.log_time)
                lasts[key] = max(lasts[key], message.log_time)
                sizes[key] += len(message.data)
        for key, ki in info.keys.items():
            ki.first_ns, ki.last_ns, ki.size_bytes = firsts.get(key), lasts.get(key), sizes.get(key, 0)
        return info
    report: dict = {}
    info = BagInfo(path, indexed=False)
    for m in stream_messages(path, report=report):
        ki = info.keys.setdefault(m.key, KeyInfo(m.key, m.typename))
        ki.add_type(m.typename)
        ki.count += 1
        ki.size_bytes += len(m.data)
        ki.first_ns = m.log_time_ns if ki.first_ns is None else min(ki.first_ns, m.log_time_ns)
        ki.last_ns = m.log_time_ns if ki.last_ns is None else max(ki.last_ns, m.log_time_ns)
        info.start_ns = m.log_time_ns if info.start_ns is None else min(info.start_ns, m.log_time_ns)
        info.end_ns = m.log_time_ns if info.end_ns is None else max(info.end_ns, m.log_time_ns)
    info.truncated = report.get("truncated", False)
    return info


def format_info(info: BagInfo) -> str:
    lines = [
        f"file:      {info.path} ({info.path.stat().st_size / 1e6:.1f} MB)",
        f"indexed:   {'yes' if info.indexed else 'no (scanned; run lagr bag recover to rebuild the index)'}"
        + ("; the file breaks off mid-record" if info.truncated else ""),
        f"profile:   {info.profile or '?'}",
        f"duration:  {info.duration_s:.2f} s" + (f" (log time {info.start_ns / 1e9:.3f} .. {info.end_ns / 1e9:.3f} s)"
                                                 if info.start_ns is not None else ""),
        f"messages:  {info.messages} on {len(info.keys)} keys",
        "",
    ]
    width = max([len(k) for k in info.keys] + [3])
    twidth = max([len(k.typename) for k in info.keys.values()] + [4])
    lines.append(f"{'key':<{width}}  {'type':<{twidth}}  {'count':>8}  {'rate Hz':>8}  {'MB':>8}")
    for key in sorted(info.keys):
        k = info.keys[key]
        lines.append(f"{key:<{width}}  {k.typename:<{twidth}}  {k.count:>8}  {k.rate_hz:>8.2f}  "
                     f"{k.size_bytes / 1e6:>8.2f}")
    return "\n".join(lines)
