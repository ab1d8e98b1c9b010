"""Pure-stdlib client of the mocapd pose protocol (protocol/SPEC.md); see docs/clients.md."""

from __future__ import annotations

from .client import Client, Subscription
from .clock import ClockSync, TimeSample, clock_sync_from
from .codec import decode_payload, encode_frame, encode_payload
from .endpoint import DEFAULT_SERVER, Endpoint, parse_endpoint
from .errors import (CapabilityError, ConnectionFailed, EncodeError, MalformedPayload,
                     MocapError, ProtocolError, ServerError)
from .framing import Message, ParseResult, parse_frame

# The package version (pyproject.toml reads it from here): the project() VERSION of the
# top-level CMakeLists.txt, which tests/packaging/test_python_package.py checks it equals.
__version__: str = "0.1.0"

__all__: list[str] = [
    "CapabilityError", "Client", "ClockSync", "ConnectionFailed", "DEFAULT_SERVER",
    "EncodeError", "Endpoint", "MalformedPayload", "Message", "MocapError", "ParseResult",
    "ProtocolError", "ServerError", "Subscription", "TimeSample", "clock_sync_from",
    "decode_payload", "encode_frame", "encode_payload", "parse_endpoint", "parse_frame",
]
