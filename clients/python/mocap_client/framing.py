"""Frame splitting (protocol/SPEC.md section 2): header checks, then payload decoding."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from . import codec, wire
from .errors import MalformedPayload


@dataclass
class Message:
    """One decoded frame: `type` is the SPEC.md name ("POSE"), `fields` as in codec.py."""

    type: str
    request_id: int
    fields: dict[str, Any] = field(default_factory=dict)


@dataclass
class ParseResult:
    status: str  # "complete", "need_more" or "bad"
    consumed: int  # bytes of the input that belonged to this frame (need_more: all of it)
    message: Message | None = None  # set when complete
    error: str = "none"  # error code name for "bad"
    recoverable: bool = False  # "bad" only: the next byte starts a new frame
    reason: str = ""
    request_id: int = 0  # from the header once it was read

    @property
    def code(self) -> int:
        return wire.ERROR_CODES.get(self.error, 0)


def parse_frame(data: bytes | bytearray | memoryview,
                max_payload_size: int = wire.MAX_PAYLOAD_SIZE, *,
                version: int = wire.PROTOCOL_VERSION) -> ParseResult:
    """Looks for one frame at the start of `data` (bytes-like), decoded in the layout of
    protocol `version` (the one WELCOME picked)."""
    data = memoryview(data)
    for i in range(min(len(data), len(wire.MAGIC))):
        if data[i] != wire.MAGIC[i]:
            return ParseResult(
                "bad", i + 1, error="bad_magic",
                reason=f"byte {i} is 0x{data[i]:02x}, expected 0x{wire.MAGIC[i]:02x} ('MCAP')",
            )
    if len(data) < wire.HEADER_SIZE:
        return ParseResult("need_more", len(data))
    _, size, type_code, flags, request_id = wire.HEADER.unpack_from(data)
    if size > max_payload_size:
        return ParseResult(
            "bad", wire.HEADER_SIZE, error="frame_too_large", request_id=request_id,
            reason=f"payload size {size} exceeds the limit of {max_payload_size}",
        )
    end = wire.HEADER_SIZE + size
    if len(data) < end:
        return ParseResult("need_more", len(data), request_id=request_id)
    type_name = wire.MESSAGE_NAMES.get(type_code)
    if type_name is None:
        return ParseResult("bad", end, error="unknown_type", recoverable=True,
                           request_id=request_id, reason=f"unknown message type 0x{type_code:04x}")
    if flags:
        return ParseResult("bad", end, error="bad_flags", recoverable=True, request_id=request_id,
                           reason=f"header flags 0x{flags:04x} of {type_name}, must be 0")
    try:
        fields = codec.decode_payload(type_name, data[wire.HEADER_SIZE : end], version)
    except MalformedPayload as error:
        return ParseResult("bad", end, error="malformed_payload", recoverable=True,
                           request_id=request_id, reason=str(error))
    return ParseResult("complete", end, message=Message(type_name, request_id, fields),
                       request_id=request_id)
