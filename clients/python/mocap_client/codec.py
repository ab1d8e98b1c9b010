"""Payload encoding and decoding of every message (protocol/SPEC.md section 5).

A message body is a plain dict with the field names of SPEC.md, the same shape as the
`fields` of protocol/vectors/messages.json: enums by name, `axis_order` as a string, DOF
limits as [min, max] floats (infinities as float("inf")), STATS entries as
{"key", "type": "u64" | "string", "value"}, POSES values flat and time-major.

Decoding validates like the C++ reference decoder and raises MalformedPayload whose text starts
with the field path ("CLIPS.clips[2].fps: must be finite and > 0, got -120.0"). Encoding
validates by decoding what it produced, so whatever encodes also decodes.
"""

import math
import struct

from . import wire
from .errors import EncodeError, MalformedPayload

_U8 = struct.Struct("<B")
_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_I32 = struct.Struct("<i")
_F64 = struct.Struct("<d")

FLAG_VELOCITIES = 0x01
FLAG_REPEAT = 0x02
FLAG_CATCH_UP = 0x04
_MIN_CLIP_BYTES = 2 + 8 + 8 + 4 + 1 + 8 + 24 + 8 + 8 + 8
_MIN_BONE_BYTES = 2 + 4 + 24 + 8 + 24 + 3 + 1 + 1


class _Reader:
    """Cursor over one payload that names the field it is reading in every error."""

    def __init__(self, message, payload):
        self.message = message
        self.data = bytes(payload)
        self.pos = 0
        self.scope = []  # element prefixes such as "clips[2]"

    def path(self, field):
        parts = [self.message] + self.scope + ([field] if field else [])
        return ".".join(parts)

    def fail(self, field, why):
        raise MalformedPayload(f"{self.path(field)}: {why}")

    def remaining(self):
        return len(self.data) - self.pos

    def take(self, size, field):
        if size > self.remaining():
            self.fail(field, f"truncated: needs {size} bytes, only {self.remaining()} left")
        chunk = self.data[self.pos : self.pos + size]
        self.pos += size
        return chunk

    def number(self, field, form):
        return form.unpack(self.take(form.size, field))[0]

    def u8(self, field):
        return self.number(field, _U8)

    def u16(self, field):
        return self.number(field, _U16)

    def u32(self, field):
        return self.number(field, _U32)

    def u64(self, field):
        return self.number(field, _U64)

    def i32(self, field):
        return self.number(field, _I32)

    def nonzero_u32(self, field):
        value = self.u32(field)
        if value == 0:
            self.fail(field, "must not be 0")
        return value

    def real(self, field, rule="finite"):
        value = self.number(field, _F64)
        if math.isnan(value):
            self.fail(field, "must not be NaN")
        if rule != "not_nan" and math.isinf(value):
            self.fail(field, f"must be finite, got {value}")
        if rule == "positive" and not value > 0:
            self.fail(field, f"must be finite and > 0, got {value}")
        if rule == "non_negative" and not value >= 0:
            self.fail(field, f"must be finite and >= 0, got {value}")
        return value

    def reals(self, field, count):
        raw = self.take(8 * count, field)
        values = list(struct.unpack(f"<{count}d", raw))
        for i, value in enumerate(values):
            if not math.isfinite(value):
                self.fail(f"{field}[{i}]", f"must be finite, got {value}")
        return values

    def boolean(self, field):
        value = self.u8(field)
        if value > 1:
            self.fail(field, f"must be 0 or 1, got {value}")
        return value == 1

    def enum(self, field, names):
        value = self.u8(field)
        if value >= len(names):
            self.fail(field, f"must be 0..{len(names) - 1}, got {value}")
        return names[value]

    def flags(self, field, allowed):
        value = self.u8(field)
        if value & ~allowed:
            self.fail(field, f"undefined bits set in 0x{value:02x}")
        return value

    def text(self, field, non_empty=False):
        size = self.u16(field)
        raw = self.take(size, field)
        try:
            value = raw.decode("utf-8")  # strict: rejects overlongs, surrogates, > U+10FFFF
        except UnicodeDecodeError as error:
            self.fail(field, f"invalid UTF-8 at byte {error.start}")
        if non_empty and not value:
            self.fail(field, "must not be empty")
        return value

    def count(self, field, form, min_element_bytes, minimum=0, maximum=None):
        value = self.number(field, form)
        if value < minimum or (maximum is not None and value > maximum):
            bound = f"{minimum}..{maximum}" if maximum is not None else f">= {minimum}"
            self.fail(field, f"must be {bound}, got {value}")
        if value * min_element_bytes > self.remaining():
            self.fail(field, f"{value} elements cannot fit in the {self.remaining()} bytes left")
        return value

    def u16_array(self, field, count):
        return list(struct.unpack(f"<{count}H", self.take(2 * count, field)))

    def element(self, field, index):
        reader = self

        class _Scope:
            def __enter__(self):
                reader.scope.append(f"{field}[{index}]")

            def __exit__(self, *exc):
                reader.scope.pop()

        return _Scope()

    def end(self):
        if self.remaining():
            raise MalformedPayload(f"{self.message}: {self.remaining()} trailing bytes")


# ---------------------------------------------------------------- decoding, per message type


def _bone_subset(r):
    count = r.count("bone_count", _U16, 2)
    bones = r.u16_array("bones", count)
    if len(set(bones)) != len(bones):
        twin = next(b for b in bones if bones.count(b) > 1)
        r.fail("bones", f"bone {twin} listed twice")
    return bones


def _layout(r):
    kind = r.enum("kind", wire.KINDS)
    velocities = bool(r.flags("flags", FLAG_VELOCITIES) & FLAG_VELOCITIES)
    count = r.count("bone_count", _U16, 3)
    bones = r.u16_array("bones", count)
    values_per_bone = list(r.take(count, "values_per_bone"))
    factor = 2 if velocities else 1
    for i, n in enumerate(values_per_bone):
        if kind == "dof_values":
            if n > 7 * factor or (velocities and n % 2):
                r.fail(f"values_per_bone[{i}]", f"must be 0..{7 * factor} for dof_values, got {n}")
        elif n != wire.VALUES_PER_BONE[kind] * factor:
            r.fail(
                f"values_per_bone[{i}]",
                f"must be {wire.VALUES_PER_BONE[kind] * factor} for {kind}, got {n}",
            )
    layout = {
        "bones": bones,
        "kind": kind,
        "values_per_bone": values_per_bone,
        "velocities": velocities,
    }
    return layout, sum(values_per_bone)


def _hello(r):
    count = r.count("version_count", _U16, 2, 1, 64)
    versions = r.u16_array("versions", count)
    for i, version in enumerate(versions):
        if version == 0:
            r.fail(f"versions[{i}]", "must not be 0")
    return {"versions": versions, "client_name": r.text("client_name")}


def _welcome(r):
    version = r.u16("version")
    if version == 0:
        r.fail("version", "must not be 0")
    max_payload = r.u32("max_payload_size")
    if not 1024 <= max_payload <= wire.MAX_PAYLOAD_SIZE:
        r.fail("max_payload_size", f"must be 1024..{wire.MAX_PAYLOAD_SIZE}, got {max_payload}")
    server_name = r.text("server_name")
    capabilities = []
    for i in range(r.count("capability_count", _U16, 2)):
        capabilities.append(r.text(f"capabilities[{i}]", non_empty=True))
    return {
        "version": version,
        "max_payload_size": max_payload,
        "server_name": server_name,
        "capabilities": capabilities,
    }


def _error(r):
    code = r.u16("code")
    if code == 0:
        r.fail("code", "must not be 0")
    return {"code": code, "failed_type": r.u16("failed_type"), "text": r.text("text")}


def _empty(r):
    return {}


def _clips(r):
    clips = []
    for i in range(r.count("clip_count", _U32, _MIN_CLIP_BYTES)):
        with r.element("clips", i):
            clip = {"name": r.text("name", non_empty=True)}
            clip["duration_s"] = r.real("duration_s", "non_negative")
            clip["fps"] = r.real("fps", "positive")
            clip["frame_count"] = r.u32("frame_count")
            clip["has_loop"] = r.boolean("has_loop")
            clip["loop_period_s"] = r.real(
                "loop_period_s", "positive" if clip["has_loop"] else "non_negative"
            )
            clip["loop_stride"] = r.reals("loop_stride", 3)
            clip["loop_yaw_per_cycle_rad"] = r.real("loop_yaw_per_cycle_rad")
            if not clip["has_loop"] and (
                clip["loop_period_s"] or any(clip["loop_stride"]) or clip["loop_yaw_per_cycle_rad"]
            ):
                r.fail("has_loop", "is 0 but the loop fields are not all 0")
            clip["fit_rms_error"] = r.real("fit_rms_error", "non_negative")
            clip["fit_max_error"] = r.real("fit_max_error", "non_negative")
            clips.append(clip)
    return {"clips": clips}


def _get_skeleton(r):
    return {"clip": r.text("clip", non_empty=True)}


def _bone(r, index, bone_count):
    bone = {"name": r.text("name", non_empty=True)}
    parent = r.i32("parent")
    if index == 0 and parent != -1:
        r.fail("parent", "the root (bone 0) must have parent -1")
    if parent < -1 or parent >= bone_count or parent == index:
        r.fail("parent", f"must be -1 or another bone's index below {bone_count}, got {parent}")
    bone["parent"] = parent
    bone["direction"] = r.reals("direction", 3)
    bone["length"] = r.real("length", "non_negative")
    bone["axis"] = r.reals("axis", 3)
    order = r.take(3, "axis_order")
    if sorted(order) != sorted(b"XYZ"):
        r.fail("axis_order", f"must be a permutation of XYZ, got {order!r}")
    bone["axis_order"] = order.decode("ascii")
    dof_count = r.u8("dof_count")
    if dof_count > 7:
        r.fail("dof_count", f"must be 0..7, got {dof_count}")
    dofs = []
    for k in range(dof_count):
        dof = r.enum(f"dofs[{k}]", wire.DOFS)
        if dof in dofs:
            r.fail(f"dofs[{k}]", "dof listed twice")
        dofs.append(dof)
    bone["dofs"] = dofs
    limits = []
    if r.boolean("has_limits"):
        for k in range(dof_count):
            with r.element("limits", k):
                low = r.real("min", "not_nan")
                high = r.real("max", "not_nan")
                if low > high:
                    r.fail("min", "is greater than max")
                limits.append([low, high])
    bone["limits"] = limits
    return bone


def _skeleton(r):
    skeleton = {"clip": r.text("clip", non_empty=True), "name": r.text("name")}
    skeleton["length_unit"] = r.real("length_unit", "positive")
    skeleton["angle_unit"] = r.enum("angle_unit", wire.ANGLE_UNITS)
    skeleton["root_position"] = r.reals("root_position", 3)
    skeleton["root_orientation"] = r.reals("root_orientation", 3)
    count = r.count("bone_count", _U16, _MIN_BONE_BYTES, 1)
    bones = []
    for i in range(count):
        with r.element("bones", i):
            bones.append(_bone(r, i, count))
    skeleton["bones"] = bones
    return skeleton


def _query(r):
    query = {"clip": r.text("clip", non_empty=True)}
    query["mode"] = r.enum("mode", wire.MODES)
    query["kind"] = r.enum("kind", wire.KINDS)
    query["velocities"] = bool(r.flags("flags", FLAG_VELOCITIES) & FLAG_VELOCITIES)
    query["bones"] = _bone_subset(r)
    query["times"] = r.reals("times", r.count("time_count", _U32, 8, 1))
    return query


def _poses(r):
    layout, per_pose = _layout(r)
    time_count = r.count("time_count", _U32, 8 * (1 + per_pose), 1)
    clip_times, values = [], []
    for t in range(time_count):
        with r.element("poses", t):
            clip_times.append(r.real("clip_time"))
            values.extend(r.reals("values", per_pose))
    return {"layout": layout, "clip_times": clip_times, "values": values}


def _subscribe(r):
    request = {"clip": r.text("clip", non_empty=True)}
    request["mode"] = r.enum("mode", wire.MODES)
    request["kind"] = r.enum("kind", wire.KINDS)
    flags = r.flags("flags", FLAG_VELOCITIES | FLAG_REPEAT | FLAG_CATCH_UP)
    request["velocities"] = bool(flags & FLAG_VELOCITIES)
    request["repeat"] = bool(flags & FLAG_REPEAT)
    request["rate_hz"] = r.real("rate_hz", "positive")
    request["start_time"] = r.real("start_time")
    request["speed"] = r.real("speed")
    request["bones"] = _bone_subset(r)
    request["catch_up"] = bool(flags & FLAG_CATCH_UP)
    return request


def _subscribed(r):
    return {"subscription_id": r.nonzero_u32("subscription_id"), "rate_hz": r.real("rate_hz", "positive")}


def _pose(r):
    pose = {"subscription_id": r.nonzero_u32("subscription_id")}
    pose["sequence"] = r.u64("sequence")
    pose["server_time_ns"] = r.u64("server_time_ns")
    pose["clip_time"] = r.real("clip_time")
    pose["dropped_frames"] = r.u32("dropped_frames")
    pose["layout"], per_pose = _layout(r)
    value_count = r.u32("value_count")
    if value_count != per_pose:
        r.fail("value_count", f"is {value_count} but the layout needs {per_pose}")
    pose["values"] = r.reals("values", per_pose)
    return pose


def _unsubscribe(r):
    return {"subscription_id": r.nonzero_u32("subscription_id")}


def _unsubscribed(r):
    return {
        "subscription_id": r.nonzero_u32("subscription_id"),
        "frames_sent": r.u64("frames_sent"),
        "frames_dropped": r.u64("frames_dropped"),
    }


def _time(r):
    return {"client_send_ns": r.u64("client_send_ns")}


def _time_reply(r):
    reply = {
        "client_send_ns": r.u64("client_send_ns"),
        "server_receive_ns": r.u64("server_receive_ns"),
        "server_send_ns": r.u64("server_send_ns"),
    }
    if reply["server_send_ns"] < reply["server_receive_ns"]:
        r.fail("server_send_ns", "is earlier than server_receive_ns")
    return reply


def _stats_reply(r):
    entries = []
    for i in range(r.count("entry_count", _U32, 2 + 1 + 2)):
        with r.element("entries", i):
            key = r.text("key", non_empty=True)
            value_type = r.u8("value_type")
            if value_type == 0:
                entries.append({"key": key, "type": "u64", "value": r.u64("value")})
            elif value_type == 1:
                entries.append({"key": key, "type": "string", "value": r.text("value")})
            else:
                r.fail("value_type", f"must be 0 (u64) or 1 (string), got {value_type}")
    keys = [entry["key"] for entry in entries]
    for key in keys:
        if keys.count(key) > 1:
            r.fail("entries", f'key "{key}" appears twice')
    return {"entries": entries}


def _reload(r):
    return {"token": r.text("token")}


def _reloaded(r):
    return {"clip_count": r.u32("clip_count")}


def _rig_control(r):
    return {
        "token": r.text("token"),
        "command": r.enum("command", wire.RIG_COMMANDS),
        "seek_time": r.real("seek_time"),
    }


def _rig_status(r):
    return {"command": r.enum("command", wire.RIG_COMMANDS), "state": r.enum("state", wire.RIG_STATES)}


def _rig_playback(r):
    return {
        "token": r.text("token"),
        "clip": r.text("clip", non_empty=True),
        "mode": r.enum("mode", wire.MODES),
        "speed": r.real("speed", "positive"),
        "loop": r.boolean("loop"),
    }


_DECODERS = {
    "HELLO": _hello,
    "WELCOME": _welcome,
    "ERROR": _error,
    "LIST_CLIPS": _empty,
    "CLIPS": _clips,
    "GET_SKELETON": _get_skeleton,
    "SKELETON": _skeleton,
    "QUERY": _query,
    "POSES": _poses,
    "SUBSCRIBE": _subscribe,
    "SUBSCRIBED": _subscribed,
    "POSE": _pose,
    "UNSUBSCRIBE": _unsubscribe,
    "UNSUBSCRIBED": _unsubscribed,
    "TIME": _time,
    "TIME_REPLY": _time_reply,
    "STATS": _empty,
    "STATS_REPLY": _stats_reply,
    "RELOAD": _reload,
    "RELOADED": _reloaded,
    "RIG_CONTROL": _rig_control,
    "RIG_STATUS": _rig_status,
    "RIG_PLAYBACK": _rig_playback,
}


def decode_payload(type_name, payload):
    """Fields of a payload of message `type_name`; MalformedPayload names the bad field."""
    reader = _Reader(type_name, payload)
    fields = _DECODERS[type_name](reader)
    reader.end()
    return fields


# ---------------------------------------------------------------- encoding


class _Writer:
    def __init__(self, message):
        self.message = message
        self.out = bytearray()

    def fail(self, field, why):
        raise EncodeError(f"{self.message}.{field}: {why}")

    def pack(self, field, form, value):
        try:
            self.out += form.pack(value)
        except (struct.error, TypeError) as error:
            self.fail(field, f"cannot encode {value!r}: {error}")

    def u8(self, field, value):
        self.pack(field, _U8, value)

    def u16(self, field, value):
        self.pack(field, _U16, value)

    def u32(self, field, value):
        self.pack(field, _U32, value)

    def u64(self, field, value):
        self.pack(field, _U64, value)

    def i32(self, field, value):
        self.pack(field, _I32, value)

    def real(self, field, value):
        self.pack(field, _F64, float(value))

    def reals(self, field, values):
        for i, value in enumerate(values):
            self.real(f"{field}[{i}]", value)

    def enum(self, field, names, value):
        if value not in names:
            self.fail(field, f"must be one of {', '.join(names)}, got {value!r}")
        self.u8(field, names.index(value))

    def text(self, field, value):
        if not isinstance(value, str):
            self.fail(field, f"must be a string, got {value!r}")
        raw = value.encode("utf-8")
        if len(raw) > 0xFFFF:
            self.fail(field, f"{len(raw)} bytes, at most 65535")
        self.u16(field, len(raw))
        self.out += raw

    def u16_list(self, count_field, field, values):
        self.u16(count_field, len(values))
        for i, value in enumerate(values):
            self.u16(f"{field}[{i}]", value)


def _write_layout(w, layout):
    w.enum("kind", wire.KINDS, layout["kind"])
    w.u8("flags", FLAG_VELOCITIES if layout["velocities"] else 0)
    bones, counts = layout["bones"], layout["values_per_bone"]
    if len(bones) != len(counts):
        w.fail("values_per_bone", "must have one entry per bone")
    w.u16_list("bone_count", "bones", bones)
    for i, count in enumerate(counts):
        w.u8(f"values_per_bone[{i}]", count)
    return sum(counts)


def _write(w, type_name, f):
    if type_name == "HELLO":
        w.u16_list("version_count", "versions", f["versions"])
        w.text("client_name", f.get("client_name", ""))
    elif type_name == "WELCOME":
        w.u16("version", f["version"])
        w.u32("max_payload_size", f["max_payload_size"])
        w.text("server_name", f["server_name"])
        w.u16("capability_count", len(f["capabilities"]))
        for i, capability in enumerate(f["capabilities"]):
            w.text(f"capabilities[{i}]", capability)
    elif type_name == "ERROR":
        w.u16("code", f["code"])
        w.u16("failed_type", f.get("failed_type", 0))
        w.text("text", f["text"])
    elif type_name in ("LIST_CLIPS", "STATS"):
        pass
    elif type_name == "CLIPS":
        w.u32("clip_count", len(f["clips"]))
        for i, clip in enumerate(f["clips"]):
            p = f"clips[{i}]."
            w.text(p + "name", clip["name"])
            w.real(p + "duration_s", clip["duration_s"])
            w.real(p + "fps", clip["fps"])
            w.u32(p + "frame_count", clip["frame_count"])
            w.u8(p + "has_loop", 1 if clip["has_loop"] else 0)
            w.real(p + "loop_period_s", clip["loop_period_s"])
            w.reals(p + "loop_stride", clip["loop_stride"])
            w.real(p + "loop_yaw_per_cycle_rad", clip["loop_yaw_per_cycle_rad"])
            w.real(p + "fit_rms_error", clip["fit_rms_error"])
            w.real(p + "fit_max_error", clip["fit_max_error"])
    elif type_name == "GET_SKELETON":
        w.text("clip", f["clip"])
    elif type_name == "SKELETON":
        w.text("clip", f["clip"])
        w.text("name", f["name"])
        w.real("length_unit", f["length_unit"])
        w.enum("angle_unit", wire.ANGLE_UNITS, f["angle_unit"])
        w.reals("root_position", f["root_position"])
        w.reals("root_orientation", f["root_orientation"])
        w.u16("bone_count", len(f["bones"]))
        for i, bone in enumerate(f["bones"]):
            p = f"bones[{i}]."
            w.text(p + "name", bone["name"])
            w.i32(p + "parent", bone["parent"])
            w.reals(p + "direction", bone["direction"])
            w.real(p + "length", bone["length"])
            w.reals(p + "axis", bone["axis"])
            order = bone["axis_order"]
            if not isinstance(order, str) or len(order.encode("ascii", "replace")) != 3:
                w.fail(p + "axis_order", f"must be 3 letters, got {order!r}")
            w.out += order.encode("ascii", "replace")
            w.u8(p + "dof_count", len(bone["dofs"]))
            for k, dof in enumerate(bone["dofs"]):
                w.enum(f"{p}dofs[{k}]", wire.DOFS, dof)
            limits = bone.get("limits", [])
            if limits and len(limits) != len(bone["dofs"]):
                w.fail(p + "limits", "must be empty or one per dof")
            w.u8(p + "has_limits", 1 if limits else 0)
            for k, (low, high) in enumerate(limits):
                w.real(f"{p}limits[{k}].min", low)
                w.real(f"{p}limits[{k}].max", high)
    elif type_name == "QUERY":
        w.text("clip", f["clip"])
        w.enum("mode", wire.MODES, f["mode"])
        w.enum("kind", wire.KINDS, f["kind"])
        w.u8("flags", FLAG_VELOCITIES if f.get("velocities") else 0)
        w.u16_list("bone_count", "bones", f.get("bones", []))
        w.u32("time_count", len(f["times"]))
        w.reals("times", f["times"])
    elif type_name == "POSES":
        per_pose = _write_layout(w, f["layout"])
        clip_times, values = f["clip_times"], f["values"]
        if len(values) != len(clip_times) * per_pose:
            w.fail("values", f"holds {len(values)} values, {len(clip_times)} poses of {per_pose} need {len(clip_times) * per_pose}")
        w.u32("time_count", len(clip_times))
        for t, clip_time in enumerate(clip_times):
            w.real(f"poses[{t}].clip_time", clip_time)
            w.reals(f"poses[{t}].values", values[t * per_pose : (t + 1) * per_pose])
    elif type_name == "SUBSCRIBE":
        w.text("clip", f["clip"])
        w.enum("mode", wire.MODES, f["mode"])
        w.enum("kind", wire.KINDS, f["kind"])
        w.u8("flags", (FLAG_VELOCITIES if f.get("velocities") else 0)
             | (FLAG_REPEAT if f.get("repeat") else 0)
             | (FLAG_CATCH_UP if f.get("catch_up") else 0))
        w.real("rate_hz", f["rate_hz"])
        w.real("start_time", f.get("start_time", 0.0))
        w.real("speed", f.get("speed", 1.0))
        w.u16_list("bone_count", "bones", f.get("bones", []))
    elif type_name == "SUBSCRIBED":
        w.u32("subscription_id", f["subscription_id"])
        w.real("rate_hz", f["rate_hz"])
    elif type_name == "POSE":
        w.u32("subscription_id", f["subscription_id"])
        w.u64("sequence", f["sequence"])
        w.u64("server_time_ns", f["server_time_ns"])
        w.real("clip_time", f["clip_time"])
        w.u32("dropped_frames", f["dropped_frames"])
        per_pose = _write_layout(w, f["layout"])
        w.u32("value_count", per_pose)
        if len(f["values"]) != per_pose:
            w.fail("values", f"holds {len(f['values'])} values, the layout needs {per_pose}")
        w.reals("values", f["values"])
    elif type_name == "UNSUBSCRIBE":
        w.u32("subscription_id", f["subscription_id"])
    elif type_name == "UNSUBSCRIBED":
        w.u32("subscription_id", f["subscription_id"])
        w.u64("frames_sent", f["frames_sent"])
        w.u64("frames_dropped", f["frames_dropped"])
    elif type_name == "TIME":
        w.u64("client_send_ns", f["client_send_ns"])
    elif type_name == "TIME_REPLY":
        w.u64("client_send_ns", f["client_send_ns"])
        w.u64("server_receive_ns", f["server_receive_ns"])
        w.u64("server_send_ns", f["server_send_ns"])
    elif type_name == "STATS_REPLY":
        w.u32("entry_count", len(f["entries"]))
        for i, entry in enumerate(f["entries"]):
            p = f"entries[{i}]."
            w.text(p + "key", entry["key"])
            if entry["type"] == "u64":
                w.u8(p + "value_type", 0)
                w.u64(p + "value", entry["value"])
            elif entry["type"] == "string":
                w.u8(p + "value_type", 1)
                w.text(p + "value", entry["value"])
            else:
                w.fail(p + "type", f'must be "u64" or "string", got {entry["type"]!r}')
    elif type_name == "RELOAD":
        w.text("token", f["token"])
    elif type_name == "RELOADED":
        w.u32("clip_count", f["clip_count"])
    elif type_name == "RIG_CONTROL":
        w.text("token", f["token"])
        w.enum("command", wire.RIG_COMMANDS, f["command"])
        w.real("seek_time", f.get("seek_time", 0.0))
    elif type_name == "RIG_STATUS":
        w.enum("command", wire.RIG_COMMANDS, f["command"])
        w.enum("state", wire.RIG_STATES, f["state"])
    elif type_name == "RIG_PLAYBACK":
        w.text("token", f.get("token", ""))
        w.text("clip", f["clip"])
        w.enum("mode", wire.MODES, f["mode"])
        w.real("speed", f["speed"])
        w.u8("loop", 1 if f["loop"] else 0)
    else:
        raise EncodeError(f"unknown message type {type_name!r}")


def encode_payload(type_name, fields):
    """Payload bytes of one message; EncodeError names the field that cannot be sent."""
    writer = _Writer(type_name)
    try:
        _write(writer, type_name, fields)
    except KeyError as missing:
        raise EncodeError(f"{type_name}: missing field {missing}") from None
    payload = bytes(writer.out)
    if len(payload) > wire.MAX_PAYLOAD_SIZE:
        raise EncodeError(f"{type_name}: payload of {len(payload)} bytes exceeds {wire.MAX_PAYLOAD_SIZE}")
    try:
        decode_payload(type_name, payload)
    except MalformedPayload as error:
        raise EncodeError(str(error)) from None
    return payload


def encode_frame(type_name, request_id, fields):
    """A whole frame: header + payload."""
    payload = encode_payload(type_name, fields)
    header = wire.HEADER.pack(wire.MAGIC, len(payload), wire.MESSAGE_TYPES[type_name], 0, request_id)
    return header + payload
