"""Exceptions of the Python client, mirroring the C++ client (clients/cpp)."""

from __future__ import annotations

from . import wire


class MocapError(Exception):
    """Base class of every client failure."""


class ConnectionFailed(MocapError):
    """The connection could not be made, broke, or a reply did not come in time."""


class ProtocolError(MocapError):
    """The server sent bytes that are not valid protocol, or a reply that does not fit."""


class EncodeError(MocapError, ValueError):
    """A message that cannot be put on the wire; the text names the message and field."""


class MalformedPayload(ProtocolError):
    """A payload failed validation; the text starts with the field path ("QUERY.times[0]")."""


class CapabilityError(MocapError):
    """The server did not offer the capability a call needs (WELCOME capabilities)."""


class ServerError(MocapError):
    """The server answered a request with ERROR."""

    def __init__(self, code: int, request_id: int, failed_type: int, text: str) -> None:
        self.code = code
        self.code_name = wire.error_name(code)
        self.request_id = request_id
        self.failed_type = failed_type
        self.text = text
        type_name = wire.MESSAGE_NAMES.get(failed_type, "frame")
        super().__init__(
            f"server error {self.code_name} ({code}) for {type_name} request {request_id}: {text}"
        )
