#!/usr/bin/env python3
"""Runs mocap-conformance against a real mocapd started on ephemeral endpoints.

mocapd listens on 127.0.0.1:0 and a Unix socket, with an auth token so the control_auth case
runs; the whole suite runs over TCP, a few cases again over the Unix socket. With the shared
CMU data present, a second mocapd serves a real CMU clip with its loop off, for the pose cases on
a real skeleton (non-zero ASF axes) and the loop_unsupported case. Fails if any case fails, if
mocapd dies during a run, or if it does not exit 0 on SIGTERM afterwards.
"""

import argparse
import pathlib
import subprocess
import sys
import tempfile
import time

TOKEN = "conformance-token"
UNIX_CASES = "handshake,split_writes,pipelining,query_fk,subscribe_rate,slow_consumer"
CMU_CASES = ("loop_unsupported,bad_bone,query_fk,query_kinds,query_subset,query_clamp,"
             "query_velocities,stream_end")
CMU_SKELETON = "mocap/cmu_09/09-run.asf"
CMU_MOTION = "mocap/cmu_09/09_06-run.amc"


def start_mocapd(mocapd, directory, extra=()):
    port_file = directory / "endpoints"
    log = open(directory / "mocapd.log", "w+b")
    process = subprocess.Popen(
        [mocapd, "--listen", "127.0.0.1:0", "--listen", f"unix:{directory / 'mocapd.sock'}",
         "--port-file", str(port_file), "--log-level", "warn", "--auth-token", TOKEN, *extra],
        stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 30
    while not port_file.exists():
        if process.poll() is not None:
            raise RuntimeError(f"mocapd exited with {process.returncode} during startup")
        if time.monotonic() > deadline:
            process.kill()
            raise RuntimeError("mocapd wrote no port file within 30 s")
        time.sleep(0.02)
    return process, log, port_file.read_text().split()


def run_suite(suite, endpoint, extra):
    command = [suite, *extra, endpoint]
    print("$", " ".join(command), flush=True)
    return subprocess.run(command).returncode


def with_mocapd(mocapd, extra, runs):
    """Starts mocapd, calls runs(tcp, unix) -> list of failures, stops it; returns failures."""
    with tempfile.TemporaryDirectory(prefix="mocap-conformance-") as name:
        directory = pathlib.Path(name)
        process, log, endpoints = start_mocapd(mocapd, directory, extra)
        failures = []
        try:
            tcp = next(e for e in endpoints if not e.startswith("unix:"))
            unix = next(e for e in endpoints if e.startswith("unix:"))
            failures += runs(tcp, unix)
            if process.poll() is not None:
                failures.append(f"mocapd died during the run (status {process.returncode})")
        finally:
            if process.poll() is None:
                process.terminate()
                try:
                    status = process.wait(timeout=10)
                    if status != 0:
                        failures.append(f"mocapd exited with {status} on SIGTERM")
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
                    failures.append("mocapd did not exit within 10 s of SIGTERM")
            log.seek(0)
            output = log.read().decode("utf-8", "replace")
            log.close()
        if failures:
            print("mocapd log:\n" + output)
        return failures


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--mocapd", required=True, help="path to the mocapd binary")
    parser.add_argument("--suite", required=True, help="path to mocap-conformance")
    parser.add_argument("--shared-data", default="", help="the shared data directory (optional)")
    args = parser.parse_args()

    def demo_runs(tcp, unix):
        failures = []
        if run_suite(args.suite, tcp, ["--token", TOKEN]) != 0:
            failures.append(f"suite over TCP ({tcp})")
        if run_suite(args.suite, unix, ["--case", UNIX_CASES]) != 0:
            failures.append(f"suite over the Unix socket ({unix})")
        return failures

    failures = with_mocapd(args.mocapd, [], demo_runs)

    data = pathlib.Path(args.shared_data) if args.shared_data else None
    if data and (data / CMU_SKELETON).is_file() and (data / CMU_MOTION).is_file():
        with tempfile.TemporaryDirectory(prefix="mocap-conformance-cfg-") as name:
            config = pathlib.Path(name) / "mocapd.toml"
            config.write_text(
                "[[clip]]\n"
                'name = "run"\n'
                f'skeleton = "{data / CMU_SKELETON}"\n'
                f'motion = "{data / CMU_MOTION}"\n'
                'loop = "off"\n')
            failures += with_mocapd(
                args.mocapd, ["--config", str(config)],
                lambda tcp, unix: [] if run_suite(args.suite, tcp, ["--case", CMU_CASES]) == 0
                else [f"suite on the CMU clip ({tcp})"])
    else:
        print(f"shared data absent ({data}): the CMU clip run is skipped", flush=True)

    if failures:
        print("FAILED: " + "; ".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
