"""Blocking pose-protocol client over TCP, TLS (stdlib ssl) or a Unix socket, mirroring clients/cpp.

One Client is one connection; it owns no thread and is not thread-safe. Requests carry
increasing ids; replies are matched by id, so send() + wait() pipeline freely. POSE frames that
arrive while a call waits are queued on their Subscription, which is an iterator.
"""

from __future__ import annotations

import collections
import socket
import ssl
import time
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, cast

from . import codec, wire
from .clock import ClockSync, TimeSample, clock_sync_from
from .endpoint import DEFAULT_SERVER, parse_endpoint
from .errors import CapabilityError, ConnectionFailed, ProtocolError, ServerError
from .framing import Message, parse_frame


class Subscription:
    """Iterating yields POSE field dicts until the stream ends (server UNSUBSCRIBED or
    unsubscribe()); each next() waits at most the client timeout (then TimeoutError)."""

    def __init__(self, client: Client, subscription_id: int, rate_hz: float) -> None:
        self.client = client
        self.subscription_id = subscription_id
        self.rate_hz = rate_hz  # what the server will actually deliver
        self.ended: dict[str, Any] | None = None  # UNSUBSCRIBED fields once the stream is over
        self._poses: collections.deque[dict[str, Any]] = collections.deque()

    def __iter__(self) -> Subscription:
        return self

    def __next__(self) -> dict[str, Any]:
        deadline = time.monotonic() + self.client.timeout
        while not self._poses:
            if self.ended is not None:
                raise StopIteration
            if not self.client._read_one(deadline):
                raise TimeoutError(
                    f"no POSE for subscription {self.subscription_id} "
                    f"within {self.client.timeout} s"
                )
        return self._poses.popleft()

    def unsubscribe(self) -> dict[str, Any]:
        """Stops the stream; frames still queued are discarded. Returns UNSUBSCRIBED fields."""
        return self.client.unsubscribe(self.subscription_id)


class Client:
    def __init__(self, address: str = DEFAULT_SERVER, client_name: str = "mocap-py/0.1",
                 versions: Sequence[int] = (wire.PROTOCOL_VERSION, wire.OLDEST_PROTOCOL_VERSION),
                 timeout: float = 5.0,
                 *, tls: bool = False, ca: str | None = None, cert: str | None = None,
                 key: str | None = None, server_name: str | None = None) -> None:
        """`address` "tls://HOST:PORT" (or `tls`) speaks TLS: the server's certificate must chain
        to `ca` (default: the system's CAs) and be for `server_name` (default: the host);
        `cert` and `key` are the client certificate for a server that asks for one."""
        self.endpoint = parse_endpoint(address)
        if tls and not self.endpoint.tls:
            if self.endpoint.kind != "tcp":
                raise ValueError(f"server address '{address}': TLS runs over TCP only")
            self.endpoint = type(self.endpoint)("tcp", host=self.endpoint.host,
                                                port=self.endpoint.port, tls=True)
        if not self.endpoint.tls and (ca or cert or key or server_name):
            raise ValueError("ca, cert, key and server_name are for TLS: use tls://HOST:PORT")
        self._tls_files = (ca, cert, key, server_name)
        self.timeout = timeout
        self.clock = ClockSync()
        self._last_id = 0
        self._pending: set[int] = set()
        self._replies: dict[int, Message] = {}
        self._time_received: dict[int, int] = {}  # TIME request id -> client receive ns
        self._subscriptions: dict[int, Subscription] = {}
        self._buffer = bytearray()
        # Frames are encoded and decoded in this version's layouts: WELCOME's from then on.
        self._protocol_version = wire.PROTOCOL_VERSION
        self._socket: socket.socket | None = self._connect()
        try:
            self.welcome = self._call(
                "HELLO", {"versions": list(versions), "client_name": client_name}, "WELCOME")
            if self.welcome["version"] not in versions:
                raise ProtocolError(f"server picked protocol version {self.welcome['version']}, "
                                    f"which this client did not offer")
            self._protocol_version = self.welcome["version"]
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------ connection

    def _connect(self) -> socket.socket:
        where = f"cannot connect to {self.endpoint}: "
        try:
            if self.endpoint.kind == "unix":
                sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                sock.settimeout(self.timeout)
                try:
                    sock.connect(self.endpoint.path)
                except BaseException:
                    sock.close()
                    raise
            else:
                sock = socket.create_connection((self.endpoint.host, self.endpoint.port),
                                                timeout=self.timeout)
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        except OSError as error:
            raise ConnectionFailed(where + str(error)) from None
        if self.endpoint.tls:
            return self._wrap_tls(sock)
        return sock

    def _wrap_tls(self, sock: socket.socket) -> socket.socket:
        ca, cert, key, server_name = self._tls_files
        where = f"TLS to {self.endpoint}: "
        try:
            context = ssl.create_default_context(cafile=ca)
            context.minimum_version = ssl.TLSVersion.TLSv1_2
            # A server that closes without close_notify ends the stream like one that sends it:
            # every frame carries its length, so a cut shows in the frame parser anyway.
            context.options |= getattr(ssl, "OP_IGNORE_UNEXPECTED_EOF", 0)
            if cert:
                context.load_cert_chain(cert, key)
        except (OSError, ssl.SSLError) as error:
            sock.close()
            raise ConnectionFailed(where + str(error)) from None
        try:
            return context.wrap_socket(sock, server_hostname=server_name or self.endpoint.host)
        except ssl.SSLCertVerificationError as error:
            sock.close()
            raise ConnectionFailed(f"TLS handshake with {self.endpoint} failed: "
                                   f"{error.verify_message}") from None
        except (OSError, ssl.SSLError) as error:
            sock.close()
            raise ConnectionFailed(f"TLS handshake with {self.endpoint} failed: {error}") from None

    def close(self) -> None:
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def version(self) -> int:
        return cast(int, self.welcome["version"])

    @property
    def capabilities(self) -> list[str]:
        return list(self.welcome["capabilities"])

    def has_capability(self, name: str) -> bool:
        return name in self.welcome["capabilities"]

    def _require(self, name: str) -> None:
        if not self.has_capability(name):
            raise CapabilityError(f"server {self.endpoint} does not offer the '{name}' capability")

    # ------------------------------------------------------------ requests and replies

    def send(self, type_name: str, fields: Mapping[str, Any] | None = None) -> int:
        """Sends one request without waiting; returns its request id."""
        if self._socket is None:
            raise ConnectionFailed(f"not connected to {self.endpoint}")
        self._last_id = (self._last_id + 1) & 0xFFFFFFFF or 1
        request_id = self._last_id
        body = dict(fields or {})
        if type_name == "TIME":
            body["client_send_ns"] = time.monotonic_ns()
        frame = codec.encode_frame(type_name, request_id, body, self._protocol_version)
        try:
            self._socket.sendall(frame)
        except OSError as error:
            self.close()
            raise ConnectionFailed(f"send to {self.endpoint} failed: {error}") from None
        self._pending.add(request_id)
        return request_id

    def wait(self, request_id: int) -> Message:
        """The reply (framing.Message) to `request_id`; ERROR raises ServerError."""
        if request_id not in self._pending and request_id not in self._replies:
            raise ValueError(f"wait: request {request_id} was not sent or was already collected")
        deadline = time.monotonic() + self.timeout
        while request_id not in self._replies:
            if not self._read_one(deadline):
                raise ConnectionFailed(f"no reply from {self.endpoint} to request {request_id} "
                                       f"within {self.timeout} s")
        reply = self._replies.pop(request_id)
        if reply.type == "ERROR":
            f = reply.fields
            raise ServerError(f["code"], reply.request_id, f["failed_type"], f["text"])
        return reply

    def _call(self, type_name: str, fields: Mapping[str, Any] | None,
              reply_type: str) -> dict[str, Any]:
        reply = self.wait(self.send(type_name, fields))
        if reply.type != reply_type:
            raise ProtocolError(f"server answered {type_name} request {reply.request_id} "
                                f"with {reply.type}")
        return reply.fields

    def _read_one(self, deadline: float) -> bool:
        """Reads until one frame is filed; False when `deadline` (monotonic s) passed first."""
        while True:
            result = parse_frame(self._buffer, version=self._protocol_version)
            if result.status == "complete":
                assert result.message is not None  # parse_frame sets it on every complete frame
                del self._buffer[: result.consumed]
                self._file(result.message)
                return True
            if result.status == "bad":
                self.close()
                raise ProtocolError(f"invalid frame from the server ({result.error}): "
                                    f"{result.reason}")
            if self._socket is None:
                raise ConnectionFailed(f"connection to {self.endpoint} is closed")
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self._socket.settimeout(left)
            try:
                chunk = self._socket.recv(65536)
            except socket.timeout:
                return False
            except OSError as error:
                self.close()
                raise ConnectionFailed(f"receive from {self.endpoint} failed: {error}") from None
            if not chunk:
                mid_frame = bool(self._buffer)
                self.close()
                raise ConnectionFailed(
                    "server closed the connection" + (" in the middle of a frame" if mid_frame else "")
                )
            self._buffer += chunk

    def _file(self, message: Message) -> None:
        fields = message.fields
        if message.type == "POSE":
            subscription = self._subscriptions.get(fields["subscription_id"])
            if subscription is not None:
                subscription._poses.append(fields)
            return
        if message.type == "SUBSCRIBED":
            # Register at once: POSE frames may follow before subscribe() collects the reply.
            self._subscriptions.setdefault(
                fields["subscription_id"],
                Subscription(self, fields["subscription_id"], fields["rate_hz"]))
        if message.type == "TIME_REPLY":
            self._time_received[message.request_id] = time.monotonic_ns()
        if message.request_id in self._pending:
            self._pending.discard(message.request_id)
            self._replies[message.request_id] = message
            return
        if message.type == "UNSUBSCRIBED":  # the server ended a stream
            subscription = self._subscriptions.pop(fields["subscription_id"], None)
            if subscription is not None:
                subscription.ended = fields
            return
        self.close()
        if message.type == "ERROR":
            raise ServerError(fields["code"], message.request_id, fields["failed_type"],
                              "unsolicited: " + fields["text"])
        raise ProtocolError(f"unexpected {message.type} from the server "
                            f"(request {message.request_id} is not outstanding)")

    # ------------------------------------------------------------ the protocol's calls

    def list_clips(self) -> list[dict[str, Any]]:
        return cast("list[dict[str, Any]]", self._call("LIST_CLIPS", {}, "CLIPS")["clips"])

    def get_skeleton(self, clip: str) -> dict[str, Any]:
        return self._call("GET_SKELETON", {"clip": clip}, "SKELETON")

    def query(self, clip: str, times: Iterable[float], mode: str = "fit",
              kind: str = "world_tips", velocities: bool = False,
              bones: Iterable[int] = ()) -> dict[str, Any]:
        """POSES fields: layout, clip_times and flat time-major values."""
        self._require("query")
        return self._call("QUERY", {"clip": clip, "mode": mode, "kind": kind,
                                    "velocities": velocities, "bones": list(bones),
                                    "times": list(times)}, "POSES")

    def subscribe(self, clip: str, rate_hz: float = 60.0, mode: str = "loop",
                  kind: str = "world_tips", velocities: bool = False, repeat: bool = False,
                  start_time: float = 0.0, speed: float = 1.0, bones: Iterable[int] = (),
                  catch_up: bool = False) -> Subscription:
        """catch_up (capability catch-up): slots the server missed arrive late, not dropped."""
        self._require("subscribe")
        if catch_up:
            self._require("catch-up")
        fields = self._call("SUBSCRIBE", {"clip": clip, "mode": mode, "kind": kind,
                                          "velocities": velocities, "repeat": repeat,
                                          "rate_hz": rate_hz, "start_time": start_time,
                                          "speed": speed, "bones": list(bones),
                                          "catch_up": catch_up}, "SUBSCRIBED")
        return self._subscriptions.setdefault(
            fields["subscription_id"],
            Subscription(self, fields["subscription_id"], fields["rate_hz"]))

    def unsubscribe(self, subscription_id: int) -> dict[str, Any]:
        ended = self._call("UNSUBSCRIBE", {"subscription_id": subscription_id}, "UNSUBSCRIBED")
        subscription = self._subscriptions.pop(subscription_id, None)
        if subscription is not None:
            subscription._poses.clear()
            subscription.ended = ended
        return ended

    def time_sample(self) -> TimeSample:
        self._require("time")
        request_id = self.send("TIME")
        reply = self.wait(request_id)
        if reply.type != "TIME_REPLY":
            raise ProtocolError(f"server answered TIME request {request_id} with {reply.type}")
        f = reply.fields
        return TimeSample(f["client_send_ns"], f["server_receive_ns"], f["server_send_ns"],
                          self._time_received.pop(request_id))

    def sync_clock(self, samples: int = 8) -> ClockSync:
        """Offset from `samples` TIME exchanges (minimum delay); also kept as self.clock."""
        if samples < 1:
            raise ValueError("sync_clock: samples must be >= 1")
        self.clock = clock_sync_from(self.time_sample() for _ in range(samples))
        return self.clock

    def server_to_local(self, server_ns: int) -> int:
        return self.clock.server_to_local(server_ns)

    def rig_control(self, command: str, token: str = "", seek_time: float = 0.0) -> str:
        """RIG_CONTROL (capability rig-control): the rig state after `command` (arm, disarm,
        estop, start, stop, seek). An e-stop needs no token."""
        self._require("rig-control")
        return cast(str, self._call("RIG_CONTROL", {"token": token, "command": command,
                                                    "seek_time": seek_time}, "RIG_STATUS")["state"])

    def rig_playback(self, clip: str, mode: str = "raw", speed: float = 1.0, loop: bool = True,
                     token: str = "") -> str:
        """RIG_PLAYBACK (capability rig-playback): what the rig plays, from time 0; refused
        while it is playing. Returns the rig state."""
        self._require("rig-playback")
        return cast(str, self._call("RIG_PLAYBACK", {"token": token, "clip": clip, "mode": mode,
                                                     "speed": speed, "loop": loop},
                                    "RIG_STATUS")["state"])

    def stats(self) -> dict[str, int | str]:
        """STATS_REPLY as {key: value} (int or str)."""
        self._require("stats")
        entries = self._call("STATS", {}, "STATS_REPLY")["entries"]
        return {entry["key"]: entry["value"] for entry in entries}
