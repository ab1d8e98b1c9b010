#!/usr/bin/env python3
"""`mocapctl bench` in both of its modes, against the real servers:

* against mocapd: queries are counted, and --server-pid reports mocapd's CPU time per request,
  which must agree with what /proc says mocapd spent over the run;
* --redis against a real redis-server (started here on a free loopback port, no persistence):
  the GET replies are counted and their server CPU reported the same way; a key that does not
  exist, a value whose size changes under the benchmark, and a server that answers with an
  error or with something that is not a bulk string are each refused with a clear message
  (the last three from a small scripted RESP server in this file).

Skips (exit 77) without redis-server.

    test_mocapctl_bench.py --mocapd PATH --mocapctl PATH
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import unittest

SKIP = 77
GET_REQUEST = b"*2\r\n$3\r\nGET\r\n$11\r\nmocap-bench\r\n"  # mocapctl bench's default key


def command_line():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--mocapd", required=True)
    parser.add_argument("--mocapctl", required=True)
    return parser.parse_args()


ARGS = command_line()


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def process_cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([ARGS.mocapctl, *args], capture_output=True, text=True,
                          timeout=timeout)


def server_cpu(output: str) -> tuple[float, float]:
    """(seconds over the run, us per request) of the "server cpu:" line."""
    match = re.search(r"server cpu: pid \d+, ([0-9.]+) s over the run, ([0-9.]+) us per request",
                      output)
    assert match, f"no server cpu line in:\n{output}"
    return float(match.group(1)), float(match.group(2))


class ScriptedResp:
    """A RESP server that answers the first GET properly and every later one with `later`."""

    def __init__(self, first: bytes, later: bytes):
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.first, self.later = first, later
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        connection, _ = self.listener.accept()
        with connection:
            answered = 0
            pending = b""
            while True:
                data = connection.recv(65536)
                if not data:
                    return
                pending += data
                while len(pending) >= len(GET_REQUEST):
                    assert pending.startswith(GET_REQUEST), pending[:40]
                    pending = pending[len(GET_REQUEST):]
                    connection.sendall(self.first if answered == 0 else self.later)
                    answered += 1

    def close(self) -> None:
        self.listener.close()


class MocapctlBench(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="mocapctl-bench-")
        port_file = os.path.join(cls.work, "port")
        cls.mocapd = subprocess.Popen([ARGS.mocapd, "--listen", "127.0.0.1:0", "--port-file",
                                       port_file, "--log-level", "error"])
        deadline = time.monotonic() + 30
        while not (os.path.exists(port_file) and pathlib.Path(port_file).read_text().strip()):
            if time.monotonic() > deadline or cls.mocapd.poll() is not None:
                raise RuntimeError("mocapd did not start")
            time.sleep(0.05)
        cls.endpoint = pathlib.Path(port_file).read_text().split()[0]
        cls.redis_port = free_port()
        cls.redis = subprocess.Popen(["redis-server", "--port", str(cls.redis_port), "--bind",
                                      "127.0.0.1", "--save", "", "--appendonly", "no"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 30
        while True:
            try:
                with socket.create_connection(("127.0.0.1", cls.redis_port), timeout=1) as s:
                    value = b"v" * 1845
                    s.sendall(b"*3\r\n$3\r\nSET\r\n$11\r\nmocap-bench\r\n$1845\r\n" + value +
                              b"\r\n")
                    if s.recv(16).startswith(b"+OK"):
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError("redis-server did not start")
            time.sleep(0.05)

    @classmethod
    def tearDownClass(cls):
        for process in (cls.mocapd, cls.redis):
            process.terminate()
            process.wait(timeout=15)
        shutil.rmtree(cls.work, ignore_errors=True)

    def check_server_cpu(self, pid: int, args: list[str]) -> None:
        before = process_cpu_seconds(pid)
        result = bench(*args, "--server-pid", str(pid))
        spent = process_cpu_seconds(pid) - before
        self.assertEqual(result.returncode, 0, result.stderr)
        requests = int(re.search(r"(?:queries|requests) (\d+)", result.stdout).group(1))
        self.assertGreater(requests, 1000, result.stdout)
        seconds, per_request = server_cpu(result.stdout)
        # /proc counts 10 ms ticks: the run's figure lies within the span measured around it.
        self.assertLessEqual(seconds, spent + 0.011, result.stdout)
        self.assertGreater(seconds, 0.0, result.stdout)
        self.assertAlmostEqual(per_request, seconds * 1e6 / requests, delta=0.01 + 0.001 *
                               per_request)

    def test_mocapd_queries_and_its_cpu_per_request(self):
        self.check_server_cpu(self.mocapd.pid, ["--server", self.endpoint, "bench",
                                                "--seconds", "1", "--kind", "world_transforms"])

    def test_redis_gets_and_its_cpu_per_request(self):
        result = bench("bench", "--redis", f"127.0.0.1:{self.redis_port}", "--seconds", "1")
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("GET mocap-bench, 4 connections x pipeline 8", result.stdout)
        self.check_server_cpu(self.redis.pid, ["bench", "--redis",
                                               f"127.0.0.1:{self.redis_port}", "--seconds", "1",
                                               "--pipeline", "16"])

    def test_a_key_that_does_not_exist_is_refused(self):
        result = bench("bench", "--redis", f"127.0.0.1:{self.redis_port}", "--get", "absent",
                       "--seconds", "1")
        self.assertNotEqual(result.returncode, 0)
        self.assertIn("redis: GET of a key that does not exist", result.stderr)

    def test_bad_replies_are_refused(self):
        good = b"$3\r\nabc\r\n"
        cases = [(b"$4\r\nabcd\r\n", "redis: value of 4 bytes, not 3"),
                 (b"-ERR wrong kind\r\n", "redis answered with an error: -ERR wrong kind"),
                 (b":12\r\n", "redis: GET answered with ':12', not a bulk string")]
        for later, message in cases:
            with self.subTest(reply=later):
                server = ScriptedResp(good, later)
                try:
                    result = bench("--timeout-ms", "3000", "bench", "--redis",
                                   f"127.0.0.1:{server.port}", "--connections", "1",
                                   "--seconds", "1", timeout=30)
                finally:
                    server.close()
                self.assertNotEqual(result.returncode, 0, result.stdout)
                self.assertIn(message, result.stderr)


if __name__ == "__main__":
    if shutil.which("redis-server") is None:
        print("SKIP: redis-server is not installed (scripts/install-deps.sh installs it)")
        sys.exit(SKIP)
    unittest.main(argv=[sys.argv[0]], verbosity=2)
