"""Starts a real mocapd (path from the MOCAPD environment variable) on an ephemeral port."""

import os
import pathlib
import subprocess
import tempfile
import time


def daemon_path():
    return os.environ.get("MOCAPD", "")


class Daemon:
    """mocapd --listen 127.0.0.1:0 --port-file F [extra args]; `address` is what it bound."""

    def __init__(self, *extra_args, startup_timeout=20.0):
        self._dir = tempfile.TemporaryDirectory(prefix="mocap-py-test-")
        port_file = pathlib.Path(self._dir.name) / "port"
        self._log = open(pathlib.Path(self._dir.name) / "mocapd.log", "w+b")
        self.process = subprocess.Popen(
            [daemon_path(), "--listen", "127.0.0.1:0", "--port-file", str(port_file),
             "--log-level", "warn", *extra_args],
            stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + startup_timeout
        while not port_file.exists():
            if self.process.poll() is not None:
                raise RuntimeError(f"mocapd exited with {self.process.returncode}: {self.log()}")
            if time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"mocapd wrote no port file within {startup_timeout} s")
            time.sleep(0.02)
        self.endpoints = port_file.read_text().split()  # in --listen order
        self.address = self.endpoints[0]
        self.dir = pathlib.Path(self._dir.name)

    def log(self):
        self._log.seek(0)
        return self._log.read().decode("utf-8", "replace")

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()
        self._dir.cleanup()
        return self.process.returncode
