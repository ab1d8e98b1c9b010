"""Payload encoding and decoding of every message (protocol/SPEC.md section 5).

A message body is a plain dict with the field names of SPEC.md, the same shape as the
`fields` of protocol/vectors/messages.json: enums by name, `axis_order` as a string, DOF
limits as [min, max] floats (infinities as float("inf")), STATS entries as
{"key", "type": "u64" | "string", "value"}, POSES values flat and time-major.

Each message layout is written down once, in `_MESSAGES` at the end of this file: one row per
row of its SPEC.md table, naming the field and its wire type (with the type's rule). Decoding
and encoding both walk that one table; a wire type knows how to read, check and write itself.

Decoding validates like the C++ reference decoder and raises MalformedPayload whose text starts
with the field path ("CLIPS.clips[2].fps: must be finite and > 0, got -120.0"). Encoding
validates by decoding what it produced, so whatever encodes also decodes.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Sequence
from typing import Any, Final, NoReturn, Protocol

from . import wire
from .errors import EncodeError, MalformedPayload

FLAG_VELOCITIES: Final[int] = 0x01
FLAG_REPEAT: Final[int] = 0x02
FLAG_CATCH_UP: Final[int] = 0x04

_F64: Final[struct.Struct] = struct.Struct("<d")
_REQUIRED: Final[object] = object()  # default of a field the encoder must be given


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _sibling(path: str, name: str) -> str:
    """Path of field `name` in the same struct as `path` ("bones[1].dofs" -> "bones[1].dof_count")."""
    head, dot, _ = path.rpartition(".")
    return head + dot + name


class _Reader:
    """Cursor over one payload; every error names the message and the field path."""

    def __init__(self, message: str, payload: bytes | bytearray | memoryview) -> None:
        self.message = message
        self.data = bytes(payload)
        self.pos = 0

    def fail(self, path: str, why: str) -> NoReturn:
        raise MalformedPayload(f"{self.message}.{path}: {why}")

    def remaining(self) -> int:
        return len(self.data) - self.pos

    def take(self, size: int, path: str) -> bytes:
        if size > self.remaining():
            self.fail(path, f"truncated: needs {size} bytes, only {self.remaining()} left")
        chunk = self.data[self.pos : self.pos + size]
        self.pos += size
        return chunk

    def unpack(self, form: struct.Struct, path: str) -> Any:
        """The one value of `form` (an int or a float, by its format)."""
        return form.unpack(self.take(form.size, path))[0]

    def end(self) -> None:
        if self.remaining():
            raise MalformedPayload(f"{self.message}: {self.remaining()} trailing bytes")


class _Writer:
    def __init__(self, message: str) -> None:
        self.message = message
        self.out = bytearray()

    def fail(self, path: str, why: str) -> NoReturn:
        raise EncodeError(f"{self.message}.{path}: {why}")

    def pack(self, path: str, form: struct.Struct, value: object) -> None:
        try:
            self.out += form.pack(value)
        except (struct.error, TypeError) as error:
            self.fail(path, f"cannot encode {value!r}: {error}")


class _Within:
    """Where a value sits: the fields of its struct (read so far, or being written) and, for an
    array element, its index and the array's length."""

    def __init__(self, fields: dict[str, Any] | None = None, index: int | None = None,
                 count: int | None = None) -> None:
        # Only the top level (the message itself) has no enclosing struct; nothing reads its
        # fields, so an empty dict stands in for "none".
        self.fields: dict[str, Any] = {} if fields is None else fields
        self.index = index
        self.count = count


# ---------------------------------------------------------------- wire types (SPEC.md section 3)
# Each has min_size (its smallest encoding, for the count checks), read(reader, path, within)
# returning the value, and write(writer, path, value, within).


class _WireType(Protocol):
    min_size: int

    def read(self, r: _Reader, path: str, within: _Within) -> Any: ...

    def write(self, w: _Writer, path: str, value: Any, within: _Within) -> None: ...


class _Int:
    """u8 … u64 and i32; optionally "≠ 0" or bounded."""

    def __init__(self, code: str, nonzero: bool = False,
                 bounds: tuple[int, int] | None = None) -> None:
        self.form = struct.Struct("<" + code)
        self.code = code
        self.min_size = self.form.size
        self.nonzero = nonzero
        self.bounds = bounds

    def check(self, r: _Reader, path: str, value: int) -> None:
        if self.nonzero and value == 0:
            r.fail(path, "must not be 0")
        if self.bounds and not self.bounds[0] <= value <= self.bounds[1]:
            r.fail(path, f"must be {self.bounds[0]}..{self.bounds[1]}, got {value}")

    def read(self, r: _Reader, path: str, within: _Within) -> int:
        value: int = r.unpack(self.form, path)
        self.check(r, path, value)
        return value

    def read_many(self, r: _Reader, path: str, count: int) -> list[int]:
        """`count` of them in one block (the elements of an array whose count was checked)."""
        values = list(struct.unpack(f"<{count}{self.code}", r.take(self.min_size * count, path)))
        if self.nonzero or self.bounds:
            for i, value in enumerate(values):
                self.check(r, f"{path}[{i}]", value)
        return values

    def write(self, w: _Writer, path: str, value: int, within: _Within) -> None:
        w.pack(path, self.form, value)


class _Real:
    """f64 under a rule: "finite", "not_nan" (±inf allowed), "positive" or "non_negative" (both
    finite). The rule may depend on earlier fields of the struct: a function of them."""

    min_size = 8

    def __init__(self, rule: str | Callable[[dict[str, Any]], str] = "finite") -> None:
        self.rule = rule

    def read(self, r: _Reader, path: str, within: _Within) -> float:
        value: float = r.unpack(_F64, path)
        rule = self.rule(within.fields) if callable(self.rule) else self.rule
        if math.isnan(value):
            r.fail(path, "must not be NaN")
        if rule != "not_nan" and math.isinf(value):
            r.fail(path, f"must be finite, got {value}")
        if rule == "positive" and not value > 0:
            r.fail(path, f"must be finite and > 0, got {value}")
        if rule == "non_negative" and not value >= 0:
            r.fail(path, f"must be finite and >= 0, got {value}")
        return value

    def write(self, w: _Writer, path: str, value: float, within: _Within) -> None:
        w.pack(path, _F64, float(value))


class _Reals:
    """Finite f64×n: a fixed n (`f64×3`), or f64[n] after its count."""

    def __init__(self, size: int = 0, count: _Count | None = None) -> None:
        self.size = size
        self.count = count
        self.min_size = 8 * size if count is None else count.min_size

    def read(self, r: _Reader, path: str, within: _Within) -> list[float]:
        if self.count is None:
            return self.read_block(r, path, self.size)
        return self.read_block(r, path, self.count.read(r, _sibling(path, self.count.name), 8))

    @staticmethod
    def read_block(r: _Reader, path: str, size: int) -> list[float]:
        values = list(struct.unpack(f"<{size}d", r.take(8 * size, path)))
        for i, value in enumerate(values):
            if not math.isfinite(value):
                r.fail(f"{path}[{i}]", f"must be finite, got {value}")
        return values

    def write(self, w: _Writer, path: str, values: Sequence[float], within: _Within) -> None:
        if self.count is not None:
            self.count.write(w, _sibling(path, self.count.name), len(values))
        self.write_block(w, path, values)

    @staticmethod
    def write_block(w: _Writer, path: str, values: Sequence[float]) -> None:
        for i, value in enumerate(values):
            w.pack(f"{path}[{i}]", _F64, float(value))


class _Bool:
    min_size = 1

    def read(self, r: _Reader, path: str, within: _Within) -> bool:
        value: int = r.unpack(_U8.form, path)
        if value > 1:
            r.fail(path, f"must be 0 or 1, got {value}")
        return value == 1

    def write(self, w: _Writer, path: str, value: object, within: _Within) -> None:
        w.pack(path, _U8.form, 1 if value else 0)


class _Enum:
    """A u8 indexing `names` (SPEC.md 4.1); the dict holds the name."""

    min_size = 1

    def __init__(self, names: tuple[str, ...]) -> None:
        self.names = names

    def read(self, r: _Reader, path: str, within: _Within) -> str:
        value: int = r.unpack(_U8.form, path)
        if value >= len(self.names):
            r.fail(path, f"must be 0..{len(self.names) - 1}, got {value}")
        return self.names[value]

    def write(self, w: _Writer, path: str, value: str, within: _Within) -> None:
        if value not in self.names:
            w.fail(path, f"must be one of {', '.join(self.names)}, got {value!r}")
        w.pack(path, _U8.form, self.names.index(value))


class _Text:
    """str: u16 byte length, then strict UTF-8; a name must not be empty."""

    min_size = 2

    def __init__(self, non_empty: bool = False) -> None:
        self.non_empty = non_empty

    def read(self, r: _Reader, path: str, within: _Within) -> str:
        raw = r.take(r.unpack(_U16.form, path), path)
        try:
            value = raw.decode("utf-8")  # strict: rejects overlongs, surrogates, > U+10FFFF
        except UnicodeDecodeError as error:
            r.fail(path, f"invalid UTF-8 at byte {error.start}")
        if self.non_empty and not value:
            r.fail(path, "must not be empty")
        return value

    def write(self, w: _Writer, path: str, value: object, within: _Within) -> None:
        if not isinstance(value, str):
            w.fail(path, f"must be a string, got {value!r}")
        raw = value.encode("utf-8")
        if len(raw) > 0xFFFF:
            w.fail(path, f"{len(raw)} bytes, at most 65535")
        w.pack(path, _U16.form, len(raw))
        w.out += raw


class _AxisOrder:
    """u8×3: an ASCII permutation of XYZ, as a 3-letter string."""

    min_size = 3

    def read(self, r: _Reader, path: str, within: _Within) -> str:
        order = r.take(3, path)
        if sorted(order) != sorted(b"XYZ"):
            r.fail(path, f"must be a permutation of XYZ, got {order!r}")
        return order.decode("ascii")

    def write(self, w: _Writer, path: str, order: object, within: _Within) -> None:
        if not isinstance(order, str) or len(order.encode("ascii", "replace")) != 3:
            w.fail(path, f"must be 3 letters, got {order!r}")
        w.out += order.encode("ascii", "replace")


class _Count:
    """The count n in front of a T[n] array (named `name`, next to the array), with its bounds.
    `fits`: n elements must fit in the bytes left (where the element size is known up front)."""

    def __init__(self, name: str, code: str, minimum: int = 0, maximum: int | None = None,
                 fits: bool = True) -> None:
        self.name = name
        self.form = struct.Struct("<" + code)
        self.min_size = self.form.size
        self.minimum = minimum
        self.maximum = maximum
        self.fits = fits

    def read(self, r: _Reader, path: str, element_size: int) -> int:
        value: int = r.unpack(self.form, path)
        if value < self.minimum or (self.maximum is not None and value > self.maximum):
            bound = f">= {self.minimum}" if self.maximum is None else f"{self.minimum}..{self.maximum}"
            r.fail(path, f"must be {bound}, got {value}")
        if self.fits and value * element_size > r.remaining():
            r.fail(path, f"{value} elements cannot fit in the {r.remaining()} bytes left")
        return value

    def write(self, w: _Writer, path: str, value: int) -> None:
        w.pack(path, self.form, value)


class _Array:
    """T[n] after its count; `distinct`: the error for an element equal to an earlier one."""

    def __init__(self, count: _Count, item: _WireType, distinct: str | None = None) -> None:
        self.count = count
        self.item = item
        self.distinct = distinct
        self.min_size = count.min_size

    def read(self, r: _Reader, path: str, within: _Within) -> list[Any]:
        size = self.count.read(r, _sibling(path, self.count.name), self.item.min_size)
        if isinstance(self.item, _Int) and not self.distinct:  # the one type with read_many
            return self.item.read_many(r, path, size)
        items: list[Any] = []
        for i in range(size):
            item = self.item.read(r, f"{path}[{i}]", _Within(within.fields, i, size))
            if self.distinct and item in items:
                r.fail(f"{path}[{i}]", self.distinct)
            items.append(item)
        return items

    def write(self, w: _Writer, path: str, items: Sequence[Any], within: _Within) -> None:
        self.count.write(w, _sibling(path, self.count.name), len(items))
        for i, item in enumerate(items):
            self.item.write(w, f"{path}[{i}]", item, _Within(within.fields, i, len(items)))


class _Struct:
    """Rows in wire order (see _Field and the rows after it); the value is a dict."""

    def __init__(self, *rows: _Row) -> None:
        self.rows = rows
        self.min_size = sum(row.min_size for row in rows)

    def read(self, r: _Reader, path: str, within: _Within) -> dict[str, Any]:
        fields: dict[str, Any] = {}
        inner = _Within(fields, within.index, within.count)
        for row in self.rows:
            row.read(r, path, inner)
        return fields

    def write(self, w: _Writer, path: str, fields: dict[str, Any], within: _Within) -> None:
        inner = _Within(fields, within.index, within.count)
        for row in self.rows:
            row.write(w, path, inner)


class _Limits:
    """`has_limits` (bool), then when set one (min, max) per DOF of `dofs`: f64 that may be
    ±inf, min ≤ max (SPEC.md 5.7). The dict holds [] or [[min, max], ...]."""

    min_size = 1

    def read(self, r: _Reader, path: str, within: _Within) -> list[list[float]]:
        if not _BOOL.read(r, _sibling(path, "has_limits"), within):
            return []
        limits: list[list[float]] = []
        for k in range(len(within.fields["dofs"])):
            low = _LIMIT.read(r, f"{path}[{k}].min", within)
            high = _LIMIT.read(r, f"{path}[{k}].max", within)
            if low > high:
                r.fail(f"{path}[{k}].min", "is greater than max")
            limits.append([low, high])
        return limits

    def write(self, w: _Writer, path: str, limits: Sequence[Sequence[float]],
              within: _Within) -> None:
        if limits and len(limits) != len(within.fields["dofs"]):
            w.fail(path, "must be empty or one per dof")
        _BOOL.write(w, _sibling(path, "has_limits"), limits, within)
        for k, (low, high) in enumerate(limits):
            _LIMIT.write(w, f"{path}[{k}].min", low, within)
            _LIMIT.write(w, f"{path}[{k}].max", high, within)


def _values_per_pose(layout: dict[str, Any]) -> int:
    values: int = sum(layout["values_per_bone"])
    return values


class _PoseValues:
    """POSE `value_count` (u32, must equal the layout's values_per_pose), then the values."""

    min_size = 4

    def read(self, r: _Reader, path: str, within: _Within) -> list[float]:
        count_path = _sibling(path, "value_count")
        needed = _values_per_pose(within.fields["layout"])
        value_count: int = r.unpack(_U32.form, count_path)
        if value_count != needed:
            r.fail(count_path, f"is {value_count} but the layout needs {needed}")
        return _Reals.read_block(r, path, needed)

    def write(self, w: _Writer, path: str, values: Sequence[float], within: _Within) -> None:
        needed = _values_per_pose(within.fields["layout"])
        w.pack(_sibling(path, "value_count"), _U32.form, needed)
        if len(values) != needed:
            w.fail(path, f"holds {len(values)} values, the layout needs {needed}")
        _Reals.write_block(w, path, values)


# ---------------------------------------------------------------- rows of a struct
# A row reads its wire bytes into the struct's dict (within.fields) and writes them from it.
# Most rows are one field; a few map one wire item to several keys or the other way round.


class _Row(Protocol):
    min_size: int

    def read(self, r: _Reader, prefix: str, within: _Within) -> None: ...

    def write(self, w: _Writer, prefix: str, within: _Within) -> None: ...


class _Field:
    """One field `name` of wire type `kind`. `default`: what the encoder writes when the dict
    lacks it. `check(value, within)`: a rule against other fields, returning the complaint.
    `flat`: its own fields are named without its name (the POSE/POSES layout: "POSE.kind")."""

    def __init__(self, name: str, kind: _WireType, default: object = _REQUIRED,
                 check: Callable[[Any, _Within], str | None] | None = None,
                 flat: bool = False) -> None:
        self.name = name
        self.kind = kind
        self.default = default
        self.check = check
        self.flat = flat
        self.min_size = kind.min_size

    def path(self, prefix: str) -> str:
        return prefix if self.flat else _join(prefix, self.name)

    def read(self, r: _Reader, prefix: str, within: _Within) -> None:
        path = self.path(prefix)
        value = self.kind.read(r, path, within)
        if self.check:
            complaint = self.check(value, within)
            if complaint:
                r.fail(path, complaint)
        within.fields[self.name] = value

    def write(self, w: _Writer, prefix: str, within: _Within) -> None:
        value: object
        if self.default is _REQUIRED:
            value = within.fields[self.name]
        else:
            value = within.fields.get(self.name, self.default)
        self.kind.write(w, self.path(prefix), value, within)


class _Flags:
    """A flags u8: each defined bit is a boolean field; undefined bits must be 0."""

    min_size = 1

    def __init__(self, name: str, bits: dict[str, int], default: object = False) -> None:
        self.name = name
        self.bits = bits  # field name -> bit
        self.defined = sum(bits.values())
        self.default = default

    def read(self, r: _Reader, prefix: str, within: _Within) -> None:
        path = _join(prefix, self.name)
        value: int = r.unpack(_U8.form, path)
        if value & ~self.defined:
            r.fail(path, f"undefined bits set in 0x{value:02x}")
        for field, bit in self.bits.items():
            within.fields[field] = bool(value & bit)

    def write(self, w: _Writer, prefix: str, within: _Within) -> None:
        value = 0
        for field, bit in self.bits.items():
            is_set: object
            if self.default is _REQUIRED:
                is_set = within.fields[field]
            else:
                is_set = within.fields.get(field, self.default)
            value |= bit if is_set else 0
        w.pack(_join(prefix, self.name), _U8.form, value)


class _Columns:
    """Arrays that share one count, one after the other (the layout's bones, values_per_bone)."""

    def __init__(self, count: _Count, *columns: tuple[str, _Int], mismatch: str) -> None:
        self.count = count
        self.columns = columns  # (name, wire type)
        self.mismatch = mismatch  # the encoder's complaint when the lengths differ
        self.min_size = count.min_size

    def read(self, r: _Reader, prefix: str, within: _Within) -> None:
        row_size = sum(kind.min_size for _, kind in self.columns)
        size = self.count.read(r, _join(prefix, self.count.name), row_size)
        for name, kind in self.columns:
            within.fields[name] = kind.read_many(r, _join(prefix, name), size)

    def write(self, w: _Writer, prefix: str, within: _Within) -> None:
        columns = [within.fields[name] for name, _ in self.columns]
        for (name, _), column in zip(self.columns[1:], columns[1:]):
            if len(columns[0]) != len(column):
                w.fail(_join(prefix, name), self.mismatch)
        self.count.write(w, _join(prefix, self.count.name), len(columns[0]))
        for (name, kind), column in zip(self.columns, columns):
            for i, item in enumerate(column):
                kind.write(w, f"{_join(prefix, name)}[{i}]", item, within)


class _Tagged:
    """A u8 tag choosing the wire type of the value after it. The dict holds the choice's name
    under `name_key` and the value under `value_key` (STATS_REPLY entries)."""

    def __init__(self, tag: str, name_key: str, value_key: str,
                 choices: dict[int, tuple[str, _WireType]]) -> None:
        self.tag = tag
        self.name_key = name_key
        self.value_key = value_key
        self.choices = choices  # tag -> (name, wire type)
        self.min_size = 1 + min(kind.min_size for _, kind in choices.values())

    def read(self, r: _Reader, prefix: str, within: _Within) -> None:
        path = _join(prefix, self.tag)
        tag: int = r.unpack(_U8.form, path)
        if tag not in self.choices:
            allowed = " or ".join(f"{code} ({name})" for code, (name, _) in self.choices.items())
            r.fail(path, f"must be {allowed}, got {tag}")
        name, kind = self.choices[tag]
        within.fields[self.name_key] = name
        within.fields[self.value_key] = kind.read(r, _join(prefix, self.value_key), within)

    def write(self, w: _Writer, prefix: str, within: _Within) -> None:
        chosen = within.fields[self.name_key]
        for tag, (name, kind) in self.choices.items():
            if chosen == name:
                w.pack(_join(prefix, self.tag), _U8.form, tag)
                kind.write(w, _join(prefix, self.value_key), within.fields[self.value_key], within)
                return
        allowed = " or ".join(f'"{name}"' for name, _ in self.choices.values())
        w.fail(_join(prefix, self.name_key), f"must be {allowed}, got {chosen!r}")


class _PoseSeries:
    """POSES `time_count` (≥ 1), then per time point its clip_time (f64) and values
    (f64[values_per_pose]); the dict holds them as the flat lists clip_times and values."""

    min_size = 4

    def read(self, r: _Reader, prefix: str, within: _Within) -> None:
        per_pose = _values_per_pose(within.fields["layout"])
        size = _TIME_COUNT.read(r, _join(prefix, _TIME_COUNT.name), 8 * (1 + per_pose))
        clip_times: list[float] = []
        values: list[float] = []
        for t in range(size):
            clip_times.append(_REAL.read(r, _join(prefix, f"poses[{t}].clip_time"), within))
            values.extend(_Reals.read_block(r, _join(prefix, f"poses[{t}].values"), per_pose))
        within.fields["clip_times"] = clip_times
        within.fields["values"] = values

    def write(self, w: _Writer, prefix: str, within: _Within) -> None:
        per_pose = _values_per_pose(within.fields["layout"])
        clip_times, values = within.fields["clip_times"], within.fields["values"]
        if len(values) != len(clip_times) * per_pose:
            w.fail(_join(prefix, "values"), f"holds {len(values)} values, {len(clip_times)} poses "
                   f"of {per_pose} need {len(clip_times) * per_pose}")
        _TIME_COUNT.write(w, _join(prefix, _TIME_COUNT.name), len(clip_times))
        for t, clip_time in enumerate(clip_times):
            _REAL.write(w, _join(prefix, f"poses[{t}].clip_time"), clip_time, within)
            _Reals.write_block(w, _join(prefix, f"poses[{t}].values"),
                               values[t * per_pose : (t + 1) * per_pose])


class _Check:
    """A rule over fields read so far, at its place in the wire order (so the first bad byte is
    the one reported). `rule(fields)` returns None or (field path, complaint)."""

    min_size = 0

    def __init__(self, rule: Callable[[dict[str, Any]], tuple[str, str] | None]) -> None:
        self.rule = rule

    def read(self, r: _Reader, prefix: str, within: _Within) -> None:
        complaint = self.rule(within.fields)
        if complaint:
            r.fail(_join(prefix, complaint[0]), complaint[1])

    def write(self, w: _Writer, prefix: str, within: _Within) -> None:
        pass  # the encoder checks by decoding its output


# ---------------------------------------------------------------- rules across fields


def _no_repeats(field: str, complaint: str, key: Callable[[Any], Any] = lambda item: item
                ) -> Callable[[dict[str, Any]], tuple[str, str] | None]:
    """The first element of `field` that occurs twice, as `complaint` formatted with it."""

    def rule(fields: dict[str, Any]) -> tuple[str, str] | None:
        keys = [key(item) for item in fields[field]]
        if len(set(keys)) == len(keys):
            return None
        twin = next(k for k in keys if keys.count(k) > 1)
        return field, complaint.format(twin)

    return rule


def _loop_fields_zero_without_loop(clip: dict[str, Any]) -> tuple[str, str] | None:
    if not clip["has_loop"] and (
        clip["loop_period_s"] or any(clip["loop_stride"]) or clip["loop_yaw_per_cycle_rad"]
    ):
        return "has_loop", "is 0 but the loop fields are not all 0"
    return None


def _loop_window_rules(clip: dict[str, Any]) -> tuple[str, str] | None:
    first, last = clip["loop_first_frame"], clip["loop_last_frame"]
    if not clip["has_loop"]:
        if first or last or clip["loop_transition_s"]:
            return "has_loop", "is 0 but the loop window fields are not all 0"
        return None
    if first >= last or last >= clip["frame_count"]:
        return "loop_last_frame", (f"must be above loop_first_frame ({first}) and below "
                                   f"frame_count ({clip['frame_count']}), got {last}")
    return None


def _parent_of_bone(parent: int, bone: _Within) -> str | None:
    # A bone is always an element of SKELETON.bones, so it has an index and a count.
    assert bone.index is not None and bone.count is not None
    if bone.index == 0 and parent != -1:
        return "the root (bone 0) must have parent -1"
    if parent < -1 or parent >= bone.count or parent == bone.index:
        return f"must be -1 or another bone's index below {bone.count}, got {parent}"
    return None


def _values_per_bone_fit_kind(layout: dict[str, Any]) -> tuple[str, str] | None:
    """SPEC.md 4.2: a fixed count per kind, doubled with velocities; dof_values 0..7 (even, ≤ 14
    with velocities)."""
    kind = layout["kind"]
    factor = 2 if layout["velocities"] else 1
    for i, n in enumerate(layout["values_per_bone"]):
        if kind == "dof_values":
            if n > 7 * factor or (layout["velocities"] and n % 2):
                return f"values_per_bone[{i}]", f"must be 0..{7 * factor} for dof_values, got {n}"
        elif n != wire.VALUES_PER_BONE[kind] * factor:
            return (f"values_per_bone[{i}]",
                    f"must be {wire.VALUES_PER_BONE[kind] * factor} for {kind}, got {n}")
    return None


def _sent_after_received(server_send_ns: int, reply: _Within) -> str | None:
    if server_send_ns < reply.fields["server_receive_ns"]:
        return "is earlier than server_receive_ns"
    return None


# ---------------------------------------------------------------- the layouts (SPEC.md 4.3, 5)

_U8: Final[_Int] = _Int("B")
_U16: Final[_Int] = _Int("H")
_U32: Final[_Int] = _Int("I")
_U64: Final[_Int] = _Int("Q")
_I32: Final[_Int] = _Int("i")
_ID: Final[_Int] = _Int("I", nonzero=True)
_REAL: Final[_Real] = _Real()
_LIMIT: Final[_Real] = _Real("not_nan")
_BOOL: Final[_Bool] = _Bool()
_TEXT: Final[_Text] = _Text()
_NAME: Final[_Text] = _Text(non_empty=True)
_MODE: Final[_Enum] = _Enum(wire.MODES)
_KIND: Final[_Enum] = _Enum(wire.KINDS)
_COMMAND: Final[_Enum] = _Enum(wire.RIG_COMMANDS)
_TIME_COUNT: Final[_Count] = _Count("time_count", "I", minimum=1)

_VELOCITIES: Final[dict[str, int]] = {"velocities": FLAG_VELOCITIES}

_BONE_SUBSET: Final[tuple[_Field, _Check]] = (
    _Field("bones", _Array(_Count("bone_count", "H"), _U16), default=[]),
    _Check(_no_repeats("bones", "bone {} listed twice")),
)

_LAYOUT: Final[_Struct] = _Struct(
    _Field("kind", _KIND),
    _Flags("flags", _VELOCITIES, default=_REQUIRED),
    _Columns(_Count("bone_count", "H"), ("bones", _U16), ("values_per_bone", _U8),
             mismatch="must have one entry per bone"),
    _Check(_values_per_bone_fit_kind),
)

_CLIP_V1_FIELDS: Final[tuple[_Row, ...]] = (
    _Field("name", _NAME),
    _Field("duration_s", _Real("non_negative")),
    _Field("fps", _Real("positive")),
    _Field("frame_count", _U32),
    _Field("has_loop", _BOOL),
    _Field("loop_period_s", _Real(lambda clip: "positive" if clip["has_loop"] else "non_negative")),
    _Field("loop_stride", _Reals(3)),
    _Field("loop_yaw_per_cycle_rad", _REAL),
    _Check(_loop_fields_zero_without_loop),
    _Field("fit_rms_error", _Real("non_negative")),
    _Field("fit_max_error", _Real("non_negative")),
)
_CLIP_V1: Final[_Struct] = _Struct(*_CLIP_V1_FIELDS)


def _clips_of(entry: _Struct) -> _Struct:
    """The CLIPS payload: a counted array of `entry` (the version's clip layout)."""
    return _Struct(_Field("clips", _Array(_Count("clip_count", "I"), entry)))


# Version 2 appends the loop window (SPEC.md 5.5).
_CLIP: Final[_Struct] = _Struct(
    *_CLIP_V1_FIELDS,
    _Field("loop_first_frame", _U32),
    _Field("loop_last_frame", _U32),
    _Field("loop_transition_s", _Real("non_negative")),
    _Check(_loop_window_rules),
)

_BONE: Final[_Struct] = _Struct(
    _Field("name", _NAME),
    _Field("parent", _I32, check=_parent_of_bone),
    _Field("direction", _Reals(3)),
    _Field("length", _Real("non_negative")),
    _Field("axis", _Reals(3)),
    _Field("axis_order", _AxisOrder()),
    _Field("dofs", _Array(_Count("dof_count", "B", maximum=7, fits=False), _Enum(wire.DOFS),
                          distinct="dof listed twice")),
    _Field("limits", _Limits(), default=[]),  # with has_limits
)

_STATS_ENTRY: Final[_Struct] = _Struct(
    _Field("key", _NAME),
    _Tagged("value_type", "type", "value", {0: ("u64", _U64), 1: ("string", _TEXT)}),
)

_MESSAGES: Final[dict[str, _Struct]] = {
    "HELLO": _Struct(
        _Field("versions", _Array(_Count("version_count", "H", minimum=1, maximum=64),
                                  _Int("H", nonzero=True))),
        _Field("client_name", _TEXT, default=""),
    ),
    "WELCOME": _Struct(
        _Field("version", _Int("H", nonzero=True)),
        _Field("max_payload_size", _Int("I", bounds=(1024, wire.MAX_PAYLOAD_SIZE))),
        _Field("server_name", _TEXT),
        _Field("capabilities", _Array(_Count("capability_count", "H"), _NAME)),
    ),
    "ERROR": _Struct(
        _Field("code", _Int("H", nonzero=True)),
        _Field("failed_type", _U16, default=0),
        _Field("text", _TEXT),
    ),
    "LIST_CLIPS": _Struct(),
    "CLIPS": _clips_of(_CLIP),
    "GET_SKELETON": _Struct(_Field("clip", _NAME)),
    "SKELETON": _Struct(
        _Field("clip", _NAME),
        _Field("name", _TEXT),
        _Field("length_unit", _Real("positive")),
        _Field("angle_unit", _Enum(wire.ANGLE_UNITS)),
        _Field("root_position", _Reals(3)),
        _Field("root_orientation", _Reals(3)),
        _Field("bones", _Array(_Count("bone_count", "H", minimum=1), _BONE)),
    ),
    "QUERY": _Struct(
        _Field("clip", _NAME),
        _Field("mode", _MODE),
        _Field("kind", _KIND),
        _Flags("flags", _VELOCITIES),
        *_BONE_SUBSET,
        _Field("times", _Reals(count=_Count("time_count", "I", minimum=1))),
    ),
    "POSES": _Struct(
        _Field("layout", _LAYOUT, flat=True),
        _PoseSeries(),
    ),
    "SUBSCRIBE": _Struct(
        _Field("clip", _NAME),
        _Field("mode", _MODE),
        _Field("kind", _KIND),
        _Flags("flags", {"velocities": FLAG_VELOCITIES, "repeat": FLAG_REPEAT,
                         "catch_up": FLAG_CATCH_UP}),
        _Field("rate_hz", _Real("positive")),
        _Field("start_time", _REAL, default=0.0),
        _Field("speed", _REAL, default=1.0),
        *_BONE_SUBSET,
    ),
    "SUBSCRIBED": _Struct(
        _Field("subscription_id", _ID),
        _Field("rate_hz", _Real("positive")),
    ),
    "POSE": _Struct(
        _Field("subscription_id", _ID),
        _Field("sequence", _U64),
        _Field("server_time_ns", _U64),
        _Field("clip_time", _REAL),
        _Field("dropped_frames", _U32),
        _Field("layout", _LAYOUT, flat=True),
        _Field("values", _PoseValues()),  # with value_count
    ),
    "UNSUBSCRIBE": _Struct(_Field("subscription_id", _ID)),
    "UNSUBSCRIBED": _Struct(
        _Field("subscription_id", _ID),
        _Field("frames_sent", _U64),
        _Field("frames_dropped", _U64),
    ),
    "TIME": _Struct(_Field("client_send_ns", _U64)),
    "TIME_REPLY": _Struct(
        _Field("client_send_ns", _U64),
        _Field("server_receive_ns", _U64),
        _Field("server_send_ns", _U64, check=_sent_after_received),
    ),
    "STATS": _Struct(),
    "STATS_REPLY": _Struct(
        _Field("entries", _Array(_Count("entry_count", "I"), _STATS_ENTRY)),
        _Check(_no_repeats("entries", 'key "{}" appears twice', key=lambda entry: entry["key"])),
    ),
    "RELOAD": _Struct(_Field("token", _TEXT)),
    "RELOADED": _Struct(_Field("clip_count", _U32)),
    "RIG_CONTROL": _Struct(
        _Field("token", _TEXT),
        _Field("command", _COMMAND),
        _Field("seek_time", _REAL, default=0.0),
    ),
    "RIG_STATUS": _Struct(
        _Field("command", _COMMAND),
        _Field("state", _Enum(wire.RIG_STATES)),
    ),
    "RIG_PLAYBACK": _Struct(
        _Field("token", _TEXT, default=""),
        _Field("clip", _NAME),
        _Field("mode", _MODE),
        _Field("speed", _Real("positive")),
        _Field("loop", _BOOL),
    ),
}


# ---------------------------------------------------------------- public entry points


# The layouts of each version: only CLIPS differs (SPEC.md 5.5).
_LAYOUTS: Final[dict[int, dict[str, _Struct]]] = {
    1: {**_MESSAGES, "CLIPS": _clips_of(_CLIP_V1)},
    2: _MESSAGES,
}


def _layout(type_name: str, version: int) -> _Struct:
    if version not in _LAYOUTS:
        raise ValueError(f"protocol version {version} is not one this client speaks "
                         f"({wire.OLDEST_PROTOCOL_VERSION}..{wire.PROTOCOL_VERSION})")
    return _LAYOUTS[version][type_name]


def decode_payload(type_name: str, payload: bytes | bytearray | memoryview,
                   version: int = wire.PROTOCOL_VERSION) -> dict[str, Any]:
    """Fields of a payload of message `type_name` in the layout of protocol `version`;
    MalformedPayload names the bad field."""
    layout = _layout(type_name, version)
    reader = _Reader(type_name, payload)
    fields = layout.read(reader, "", _Within())
    reader.end()
    return fields


def encode_payload(type_name: str, fields: dict[str, Any],
                   version: int = wire.PROTOCOL_VERSION) -> bytes:
    """Payload bytes of one message in the layout of protocol `version`; EncodeError names the
    field that cannot be sent."""
    try:
        layout = _layout(type_name, version)
    except (KeyError, TypeError):
        raise EncodeError(f"unknown message type {type_name!r}") from None
    except ValueError as error:  # a version this client does not speak
        raise EncodeError(str(error)) from None
    writer = _Writer(type_name)
    try:
        layout.write(writer, "", fields, _Within())
    except KeyError as missing:
        raise EncodeError(f"{type_name}: missing field {missing}") from None
    payload = bytes(writer.out)
    if len(payload) > wire.MAX_PAYLOAD_SIZE:
        raise EncodeError(f"{type_name}: payload of {len(payload)} bytes exceeds {wire.MAX_PAYLOAD_SIZE}")
    try:
        decode_payload(type_name, payload, version)
    except MalformedPayload as error:
        raise EncodeError(str(error)) from None
    return payload


def encode_frame(type_name: str, request_id: int, fields: dict[str, Any],
                 version: int = wire.PROTOCOL_VERSION) -> bytes:
    """A whole frame: header + payload."""
    payload = encode_payload(type_name, fields, version)
    header = wire.HEADER.pack(wire.MAGIC, len(payload), wire.MESSAGE_TYPES[type_name], 0, request_id)
    return header + payload
