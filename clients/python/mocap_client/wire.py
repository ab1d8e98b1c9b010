"""Wire constants of the mocapd pose protocol (protocol/SPEC.md sections 2, 4 and 6)."""

from __future__ import annotations

import struct
from typing import Final

# The newest protocol version; every one from OLDEST_PROTOCOL_VERSION on is spoken (SPEC.md 7).
PROTOCOL_VERSION: Final[int] = 2
OLDEST_PROTOCOL_VERSION: Final[int] = 1
MAGIC: Final[bytes] = b"MCAP"
HEADER_SIZE: Final[int] = 16
MAX_PAYLOAD_SIZE: Final[int] = 16 * 1024 * 1024
# magic[4] | payload_size u32 | type u16 | flags u16 | request_id u32, little-endian.
HEADER: Final[struct.Struct] = struct.Struct("<4sIHHI")

MESSAGE_TYPES: Final[dict[str, int]] = {
    "HELLO": 0x0001,
    "WELCOME": 0x0002,
    "ERROR": 0x0003,
    "LIST_CLIPS": 0x0010,
    "CLIPS": 0x0011,
    "GET_SKELETON": 0x0012,
    "SKELETON": 0x0013,
    "QUERY": 0x0020,
    "POSES": 0x0021,
    "SUBSCRIBE": 0x0030,
    "SUBSCRIBED": 0x0031,
    "POSE": 0x0032,
    "UNSUBSCRIBE": 0x0033,
    "UNSUBSCRIBED": 0x0034,
    "TIME": 0x0040,
    "TIME_REPLY": 0x0041,
    "STATS": 0x0042,
    "STATS_REPLY": 0x0043,
    "RELOAD": 0x0050,
    "RELOADED": 0x0051,
    "RIG_CONTROL": 0x0052,
    "RIG_STATUS": 0x0053,
    "RIG_PLAYBACK": 0x0054,
}
MESSAGE_NAMES: Final[dict[int, str]] = {code: name for name, code in MESSAGE_TYPES.items()}

ERROR_CODES: Final[dict[str, int]] = {
    "bad_magic": 1,
    "frame_too_large": 2,
    "unknown_type": 3,
    "bad_flags": 4,
    "malformed_payload": 5,
    "unsupported_version": 16,
    "handshake_required": 17,
    "unexpected_message": 18,
    "unknown_clip": 32,
    "invalid_argument": 33,
    "unknown_subscription": 34,
    "unsupported": 35,
    "unauthorized": 48,
    "rig_unavailable": 49,
    "resource_exhausted": 64,
    "internal": 65,
}
ERROR_NAMES: Final[dict[int, str]] = {code: name for name, code in ERROR_CODES.items()}
FATAL_FRAMING_ERRORS: Final[set[int]] = {ERROR_CODES["bad_magic"], ERROR_CODES["frame_too_large"]}

# Enums (section 4.1), indexed by their wire value.
MODES: Final[tuple[str, ...]] = ("raw", "fit", "loop")
KINDS: Final[tuple[str, ...]] = ("dof_values", "local_quaternions", "world_transforms", "world_tips")
DOFS: Final[tuple[str, ...]] = ("rx", "ry", "rz", "tx", "ty", "tz", "l")
ANGLE_UNITS: Final[tuple[str, ...]] = ("degrees", "radians")
RIG_COMMANDS: Final[tuple[str, ...]] = ("arm", "disarm", "estop", "start", "stop", "seek", "select")
RIG_STATES: Final[tuple[str, ...]] = ("disarmed", "armed", "running", "estopped", "fault")

# Values per bone without velocities (section 4.2); dof_values: the bone's dof count.
VALUES_PER_BONE: Final[dict[str, int]] = {"local_quaternions": 4, "world_transforms": 7, "world_tips": 3}


def error_name(code: int) -> str:
    """Lower-case name of an error code; "unknown" for codes this version does not define."""
    return ERROR_NAMES.get(code, "unknown")
