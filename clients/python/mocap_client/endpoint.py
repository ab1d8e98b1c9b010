"""Server addresses: "host:port", "[ipv6]:port", "unix:/path", or "tls://host:port" for TLS
(same rules as the C++ client)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, NoReturn

DEFAULT_SERVER: Final[str] = "127.0.0.1:47800"


@dataclass(frozen=True)
class Endpoint:
    kind: str  # "tcp" or "unix"
    host: str = ""
    port: int = 0
    path: str = ""
    tls: bool = False  # tcp only: TLS around the protocol

    def __str__(self) -> str:
        if self.kind == "unix":
            return "unix:" + self.path
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{'tls://' if self.tls else ''}{host}:{self.port}"


def parse_endpoint(text: str) -> Endpoint:
    """Endpoint of `text`; ValueError naming the problem otherwise."""

    def reject(why: str) -> NoReturn:
        raise ValueError(
            f"server address '{text}': {why} (expected HOST:PORT, [IPV6]:PORT or unix:/PATH)"
        )

    if text.startswith("tls://"):
        if text.startswith("tls://unix:"):
            reject("TLS runs over TCP only, not a unix socket")
        try:
            inner = parse_endpoint(text[len("tls://") :])
        except ValueError as error:
            raise ValueError(str(error).replace(f"'{text[len('tls://'):]}'", f"'{text}'", 1)) from None
        return Endpoint("tcp", host=inner.host, port=inner.port, tls=True)
    if text.startswith("unix:"):
        if len(text) == len("unix:"):
            reject("empty socket path")
        return Endpoint("unix", path=text[len("unix:") :])
    if text.startswith("["):
        close = text.find("]")
        if close < 0:
            reject("missing ']' after the IPv6 address")
        host, rest = text[1:close], text[close + 1 :]
        if not rest.startswith(":"):
            reject("missing ':port' after ']'")
        port = rest[1:]
    else:
        colon = text.rfind(":")
        if colon < 0:
            reject("missing ':port'")
        host, port = text[:colon], text[colon + 1 :]
        if ":" in host:
            reject("an IPv6 address needs brackets")
    if not host:
        reject("empty host")
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        reject(f"port '{port}' is not a number in 1..65535")
    return Endpoint("tcp", host=host, port=int(port))
