"""NTP-style clock offset from TIME exchanges (protocol/SPEC.md 5.16)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class TimeSample:
    """t0 client send, t1 server receive, t2 server send, t3 client receive (ns)."""

    t0: int
    t1: int
    t2: int
    t3: int

    @property
    def offset_ns(self) -> int:
        """Server clock minus client clock: ((t1 - t0) + (t2 - t3)) / 2."""
        return ((self.t1 - self.t0) + (self.t2 - self.t3)) // 2

    @property
    def delay_ns(self) -> int:
        """Round trip without the server's processing: (t3 - t0) - (t2 - t1)."""
        return (self.t3 - self.t0) - (self.t2 - self.t1)


@dataclass(frozen=True)
class ClockSync:
    offset_ns: int = 0
    delay_ns: int = 0
    sample_count: int = 0

    def server_to_local(self, server_ns: int) -> int:
        """Client-clock (time.monotonic_ns) nanoseconds of a server timestamp."""
        return server_ns - self.offset_ns

    def local_to_server(self, local_ns: int) -> int:
        return local_ns + self.offset_ns


def clock_sync_from(samples: Iterable[TimeSample]) -> ClockSync:
    """The minimum-delay sample (least queueing, most symmetric paths) of `samples`."""
    collected = list(samples)
    if not collected:
        raise ValueError("clock sync: no TIME samples")
    best = min(collected, key=lambda sample: sample.delay_ns)
    return ClockSync(best.offset_ns, best.delay_ns, len(collected))
