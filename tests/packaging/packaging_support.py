"""Shared by test_install.py and test_package.py: arguments, commands, a mocapd to talk to."""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

SKIP = 77  # CTest SKIP_RETURN_CODE


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--build-dir", type=pathlib.Path, required=True)
    parser.add_argument("--source-dir", type=pathlib.Path, required=True)
    parser.add_argument("--version", required=True)
    for name in ("bindir", "libdir", "includedir", "sysconfdir", "datadir", "mandir", "docdir"):
        parser.add_argument(f"--{name}", required=True)
    parser.add_argument("--man-pages", choices=("0", "1"), required=True)
    args, unittest_args = parser.parse_known_args()
    return args, [sys.argv[0]] + unittest_args


def run(command, *, env=None, cwd=None, timeout=300):
    """Runs `command`; returns its stdout, or fails with everything it printed."""
    result = subprocess.run([str(part) for part in command], capture_output=True, text=True,
                            env=env, cwd=cwd, timeout=timeout)
    if result.returncode != 0:
        raise AssertionError(
            f"{' '.join(str(part) for part in command)} exited with {result.returncode}\n"
            f"--- stdout\n{result.stdout}\n--- stderr\n{result.stderr}")
    return result.stdout


def pose_lines(text):
    """The "  root X Y Z" line of `mocapctl query CLIP --times T --bones 0` (or print_pose)."""
    return [line for line in text.splitlines() if line.startswith("  root ")]


class Mocapd:
    """A mocapd (any binary: the installed or the unpacked one) on its embedded demo clip,
    listening on a Unix socket and on a free loopback TCP port."""

    def __init__(self, binary, env=None):
        self._dir = tempfile.TemporaryDirectory(prefix="mocapd-")
        work = pathlib.Path(self._dir.name)
        self.unix_endpoint = f"unix:{work / 'mocapd.sock'}"
        port_file = work / "endpoints"
        self._log = open(work / "mocapd.log", "w+")
        self._process = subprocess.Popen(
            [str(binary), "--listen", self.unix_endpoint, "--listen", "127.0.0.1:0",
             "--port-file", str(port_file)],
            stdout=self._log, stderr=subprocess.STDOUT, env=env)
        deadline = time.monotonic() + 30
        while not (port_file.exists() and len(port_file.read_text().split()) == 2):
            if self._process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise AssertionError(f"{binary} did not start:\n{self.log()}")
            time.sleep(0.05)
        endpoints = port_file.read_text().split()
        self.tcp_endpoint = next(e for e in endpoints if not e.startswith("unix:"))

    def log(self):
        self._log.seek(0)
        return self._log.read()

    def stop(self):
        if self._process.poll() is None:
            self._process.terminate()
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
        self._log.close()
        self._dir.cleanup()


def environment_with(**overrides):
    env = dict(os.environ)
    env.update({key: str(value) for key, value in overrides.items()})
    return env
