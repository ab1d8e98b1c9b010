#!/usr/bin/env python3
"""`mocapctl bench` in both of its modes, against the real servers:

* against mocapd: queries are counted, and --server-pid reports mocapd's CPU time per request,
  which must agree with what /proc says mocapd spent over the run; a pid whose /proc entry
  cannot be read is refused before anything connects;
* --redis against a real redis-server (started here on a free loopback port, no persistence):
  the GET replies are counted and their server CPU reported the same way; a key that does not
  exist, a value whose size changes under the benchmark, and a server that answers with an
  error or with something that is not a bulk string are each refused with a clear message
  (the last three from a small scripted RESP server in this file);
* over TLS (a test CA and server certificate made with the `openssl` command in a temporary
  folder): against a tls:// mocapd listener, and against redis-server's TLS port, replies are
  counted and the report names the TLS version; a server whose certificate does not chain to
  --ca fails with the handshake's reason and a nonzero exit.

The redis parts skip, with a message, without redis-server (or one built without TLS); the TLS
parts skip without the openssl command. All skipped: exit 77.

    test_mocapctl_bench.py --mocapd PATH --mocapctl PATH
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import shutil
import socket
import ssl
import subprocess
import sys
import tempfile
import threading
import time
import unittest

SKIP = 77
GET_REQUEST = b"*2\r\n$3\r\nGET\r\n$11\r\nmocap-bench\r\n"  # mocapctl bench's default key
BENCH_VALUE = b"v" * 1845  # what the redis servers hold at that key between tests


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


def start_mocapd(args: list[str], port_file: str) -> tuple[subprocess.Popen, list[str]]:
    """mocapd with `args`, once it has written its endpoints to `port_file`."""
    process = subprocess.Popen([ARGS.mocapd, *args, "--port-file", port_file])
    deadline = time.monotonic() + 30
    while not (os.path.exists(port_file) and pathlib.Path(port_file).read_text().strip()):
        if time.monotonic() > deadline or process.poll() is not None:
            process.kill()
            raise RuntimeError(f"mocapd {' '.join(args)} did not start")
        time.sleep(0.05)
    return process, pathlib.Path(port_file).read_text().split()


def set_bench_value(connect, value: bytes) -> bool:
    """SETs the benchmark key to `value` over connect() (a socket); False while it fails."""
    try:
        with connect() as s:
            s.sendall(b"*3\r\n$3\r\nSET\r\n$11\r\nmocap-bench\r\n$%d\r\n" % len(value) +
                      value + b"\r\n")
            return s.recv(16).startswith(b"+OK")
    except OSError:
        return False


def wait_for_redis(process: subprocess.Popen, set_value) -> bool:
    """Waits until set_value() works (a SET of the benchmark key); False when `process` exits
    first, RuntimeError when 30 s pass."""
    deadline = time.monotonic() + 30
    while not set_value():
        if process.poll() is not None:
            return False
        if time.monotonic() > deadline:
            raise RuntimeError(f"{' '.join(process.args)} did not answer a SET within 30 s")
        time.sleep(0.05)
    return True


def openssl(*args: str, cwd: str) -> None:
    result = subprocess.run(["openssl", *args], cwd=cwd, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"openssl {' '.join(args)}: {result.stderr}")


def make_pki(folder: str) -> None:
    """ca.pem, other-ca.pem and server.pem/server.key (localhost, 127.0.0.1, signed by ca)."""
    for ca in ("ca", "other-ca"):
        openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                "-nodes", "-keyout", f"{ca}.key", "-out", f"{ca}.pem", "-days", "2", "-subj",
                f"/CN={ca} of test_mocapctl_bench", cwd=folder)
    openssl("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
            "-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=localhost", cwd=folder)
    pathlib.Path(folder, "server.ext").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n")
    openssl("x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
            "-CAcreateserial", "-out", "server.pem", "-days", "2", "-extfile", "server.ext",
            cwd=folder)


def sane_run(test: unittest.TestCase, result: subprocess.CompletedProcess, counted: str) -> None:
    """A successful bench over TLS: many requests counted, the report says TLSv1.x."""
    test.assertEqual(result.returncode, 0, result.stderr)
    counts = re.search(rf"{counted} (\d+) \(([0-9.]+)/s\)", result.stdout)
    test.assertTrue(counts, result.stdout)
    test.assertGreater(int(counts.group(1)), 100, result.stdout)
    if counted == "queries":
        poses = re.search(r"poses (\d+)", result.stdout)
        test.assertGreater(int(poses.group(1)), 100, result.stdout)
    test.assertRegex(result.stdout, r"connection: tls://127\.0\.0\.1:\d+, TLSv1\.[23], "
                     r"handshakes before the timed run")
    p50, p99 = map(float, re.search(r"p50 ([0-9.]+) .* p99 ([0-9.]+)", result.stdout).groups())
    test.assertTrue(0 < p50 <= p99, result.stdout)


class MocapctlBenchServerPid(unittest.TestCase):
    def test_a_pid_that_cannot_be_read_is_refused_before_connecting(self):
        ended = subprocess.Popen(["true"])
        ended.wait()  # reaped: no /proc entry
        result = bench("--server", f"127.0.0.1:{free_port()}", "bench", "--seconds", "1",
                       "--server-pid", str(ended.pid))
        self.assertEqual(result.returncode, 2, result.stderr)
        # The pid's error, not the unreachable server's.
        self.assertIn(f"--server-pid: cannot read /proc/{ended.pid}/stat", result.stderr)


@unittest.skipIf(shutil.which("redis-server") is None,
                 "redis-server is not installed (scripts/install-deps.sh installs it)")
class MocapctlBench(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="mocapctl-bench-")
        cls.mocapd, endpoints = start_mocapd(["--listen", "127.0.0.1:0", "--log-level", "error"],
                                             os.path.join(cls.work, "port"))
        cls.endpoint = endpoints[0]
        cls.redis_port = free_port()
        cls.redis = subprocess.Popen(["redis-server", "--port", str(cls.redis_port), "--bind",
                                      "127.0.0.1", "--save", "", "--appendonly", "no"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        connect = lambda: socket.create_connection(("127.0.0.1", cls.redis_port), timeout=1)
        if not wait_for_redis(cls.redis, lambda: set_bench_value(connect, BENCH_VALUE)):
            raise RuntimeError("redis-server exited as it started")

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


@unittest.skipIf(shutil.which("openssl") is None, "the openssl command is not installed")
class MocapctlBenchTls(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="mocapctl-bench-tls-")
        make_pki(cls.work)
        cls.ca = os.path.join(cls.work, "ca.pem")
        cls.other_ca = os.path.join(cls.work, "other-ca.pem")
        config = pathlib.Path(cls.work, "mocapd.toml")
        config.write_text(f'[server]\nlisten = ["tls://127.0.0.1:0"]\n[server.tls]\n'
                          f'certificate = "{cls.work}/server.pem"\n'
                          f'private_key = "{cls.work}/server.key"\n[log]\nlevel = "error"\n')
        cls.mocapd, endpoints = start_mocapd(["--config", str(config)],
                                             os.path.join(cls.work, "port"))
        cls.mocapd_tls = endpoints[0]
        cls.redis, cls.redis_missing = None, None
        if shutil.which("redis-server") is None:
            cls.redis_missing = "redis-server is not installed (scripts/install-deps.sh installs it)"
            return
        cls.redis_port = free_port()
        cls.redis_log = open(os.path.join(cls.work, "redis.log"), "w")
        cls.redis = subprocess.Popen(
            ["redis-server", "--port", "0", "--tls-port", str(cls.redis_port), "--bind",
             "127.0.0.1", "--tls-cert-file", f"{cls.work}/server.pem", "--tls-key-file",
             f"{cls.work}/server.key", "--tls-ca-cert-file", cls.ca, "--tls-auth-clients", "no",
             "--save", "", "--appendonly", "no"], stdout=cls.redis_log, stderr=subprocess.STDOUT)
        if not wait_for_redis(cls.redis, lambda: cls.set_redis_value(BENCH_VALUE)):
            cls.redis_missing = ("redis-server did not start with TLS (built without it?): " +
                                 pathlib.Path(cls.work, "redis.log").read_text()[-300:])
            cls.redis = None

    @classmethod
    def tearDownClass(cls):
        for process in (cls.mocapd, cls.redis):
            if process is not None:
                process.terminate()
                process.wait(timeout=15)
        shutil.rmtree(cls.work, ignore_errors=True)

    @classmethod
    def set_redis_value(cls, value: bytes) -> bool:
        context = ssl.create_default_context(cafile=cls.ca)
        return set_bench_value(lambda: context.wrap_socket(
            socket.create_connection(("127.0.0.1", cls.redis_port), timeout=5),
            server_hostname="127.0.0.1"), value)

    def need_redis(self):
        if self.redis is None:
            self.skipTest(self.redis_missing)

    def test_mocapd_over_tls(self):
        sane_run(self, bench("--server", self.mocapd_tls, "--ca", self.ca, "bench", "--seconds",
                             "1", "--kind", "world_transforms"), "queries")

    def test_mocapd_over_tls_with_the_tls_flag_many_connections_and_threads(self):
        host_port = self.mocapd_tls.removeprefix("tls://")
        sane_run(self, bench("--server", host_port, "--tls", "--ca", self.ca, "bench",
                             "--seconds", "1", "--connections", "16", "--pipeline", "16",
                             "--threads", "2", "--times-per-query", "20"), "queries")

    def test_mocapd_with_a_wrong_ca_fails_clearly(self):
        result = bench("--server", self.mocapd_tls, "--ca", self.other_ca, "bench", "--seconds",
                       "1")
        self.assertNotEqual(result.returncode, 0, result.stdout)
        self.assertIn(f"TLS handshake with {self.mocapd_tls} failed: certificate verify failed",
                      result.stderr)

    def test_redis_over_tls(self):
        self.need_redis()
        endpoint = f"tls://127.0.0.1:{self.redis_port}"
        sane_run(self, bench("--ca", self.ca, "bench", "--redis", endpoint, "--seconds", "1"),
                 "requests")
        # --tls with a HOST:PORT, and large TLS replies: 64 KiB values, 16 deep.
        self.assertTrue(self.set_redis_value(b"w" * 65536))
        try:
            sane_run(self, bench("--tls", "--ca", self.ca, "bench", "--redis",
                                 f"127.0.0.1:{self.redis_port}", "--connections", "2",
                                 "--pipeline", "16", "--seconds", "1"), "requests")
        finally:
            self.set_redis_value(BENCH_VALUE)

    def test_redis_with_a_wrong_ca_fails_clearly(self):
        self.need_redis()
        endpoint = f"tls://127.0.0.1:{self.redis_port}"
        result = bench("--ca", self.other_ca, "bench", "--redis", endpoint, "--seconds", "1")
        self.assertEqual(result.returncode, 1, result.stdout)
        self.assertIn(f"TLS handshake with {endpoint} failed: certificate verify failed",
                      result.stderr)

    def test_tls_options_without_tls_are_refused(self):
        result = bench("--ca", self.ca, "bench", "--redis", "127.0.0.1:6379", "--seconds", "1")
        self.assertEqual(result.returncode, 2, result.stdout)
        self.assertIn("--ca is for TLS: add --tls or use --redis tls://HOST:PORT", result.stderr)


if __name__ == "__main__":
    outcome = unittest.main(argv=[sys.argv[0]], verbosity=2, exit=False).result
    if not outcome.wasSuccessful():
        sys.exit(1)
    if outcome.skipped and len(outcome.skipped) == outcome.testsRun:
        sys.exit(SKIP)
