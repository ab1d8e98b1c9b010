#!/usr/bin/env python3
"""Runs mocap-conformance against a real mocapd started on ephemeral endpoints.

mocapd listens on 127.0.0.1:0 and a Unix socket, with an auth token so the control_auth case
runs; the whole suite runs over TCP, a few cases again over the Unix socket. With the shared
CMU data present, a second mocapd serves a real CMU clip with its loop off, for the pose cases on
a real skeleton (non-zero ASF axes) and the loop_unsupported case. A third mocapd announces
max_payload_size 1024, for the cases about frames larger than it before WELCOME. Fails if any
case fails, if mocapd dies during a run, or if it does not exit 0 on SIGTERM afterwards.

With --rig RIG.toml (the `conformance_rig` test, a simulated rig) every mocapd also drives that
rig, and only the cases that involve it run (with --allow-motion: the rig is simulated): the
RIG_PLAYBACK cases and rig_deadman must then PASS, not skip, on the demo clip and (with the shared
data) on the CMU clip without a loop.

With --roles (the `conformance_roles` test) mocapd drives the simulated rig and holds one
credential per role (observer and operator tokens in [[server.credentials]], the --auth-token
being the rig credential), and only the role cases run, with every token and --allow-motion:
once with anonymous_role = "none" (--session-role none), once with the default "auto" (observer,
the suite's default), and each of the four must PASS. The plain run requires them to SKIP (no
tokens given).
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
RIG_CASES = ["rig_playback", "rig_playback_fields", "rig_deadman"]
RIG_RUN_CASES = ",".join(RIG_CASES + ["reserved_messages", "control_auth"])
SMALL_LIMIT_CASES = "hello_above_max_payload,non_utf8_clip_names"
ROLE_CASES = ["roles_session", "roles_token_observer", "roles_token_operator", "roles_token_rig"]
ROLE_TOKENS = {"observer": "conformance-observer", "operator": "conformance-operator",
               "rig": TOKEN}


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


def run_suite(suite, endpoint, extra, must_pass=(), must_skip=()):
    """Runs the suite; 0 when it passed, every case named in must_pass printed PASS and every
    one in must_skip printed SKIP."""
    command = [suite, *extra, endpoint]
    print("$", " ".join(command), flush=True)
    result = subprocess.run(command, stdout=subprocess.PIPE, text=True)
    print(result.stdout, end="", flush=True)
    lines = result.stdout.splitlines()
    missing = [name for name in must_pass if f"PASS {name}" not in lines]
    if missing:
        print("did not pass (skipped or absent): " + ", ".join(missing), flush=True)
        return 1
    not_skipped = [name for name in must_skip
                   if not any(line.startswith(f"SKIP {name}: ") for line in lines)]
    if not_skipped:
        print("did not skip: " + ", ".join(not_skipped), flush=True)
        return 1
    return result.returncode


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


def role_runs(mocapd, suite, rig):
    """The role cases against mocapd with one credential per role; 0 when all passed."""
    tokens = [argument for role, token in ROLE_TOKENS.items()
              for argument in ("--role-token", f"{role}={token}")]
    credentials = "".join(
        f'[[server.credentials]]\nname = "conformance-{role}"\ntoken = "{token}"\n'
        f'role = "{role}"\n' for role, token in ROLE_TOKENS.items() if role != "rig")
    failures = []
    for anonymous, session in (("none", ["--session-role", "none"]), ("auto", [])):
        with tempfile.TemporaryDirectory(prefix="mocap-conformance-roles-") as name:
            config = pathlib.Path(name) / "mocapd.toml"
            config.write_text(f'[server]\nanonymous_role = "{anonymous}"\n' + credentials)
            failures += with_mocapd(
                mocapd, ["--config", str(config), *rig],
                lambda tcp, unix: [] if run_suite(
                    suite, tcp,
                    [*tokens, *session, "--allow-motion", "--case", ",".join(ROLE_CASES)],
                    ROLE_CASES) == 0
                else [f"role cases with anonymous_role {anonymous} ({tcp})"])
    if failures:
        print("FAILED: " + "; ".join(failures))
        return 1
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--mocapd", required=True, help="path to the mocapd binary")
    parser.add_argument("--suite", required=True, help="path to mocap-conformance")
    parser.add_argument("--shared-data", default="", help="the shared data directory (optional)")
    parser.add_argument("--rig", default="", help="a rig file: run the rig cases with it")
    parser.add_argument("--roles", action="store_true",
                        help="run only the role cases, against servers with a credential per role "
                        "(needs --rig)")
    args = parser.parse_args()
    rig = ["--rig", args.rig] if args.rig else []
    if args.roles:
        if not args.rig:
            parser.error("--roles needs --rig (the role matrix covers RIG_CONTROL)")
        return role_runs(args.mocapd, args.suite, rig)

    def demo_runs(tcp, unix):
        failures = []
        if args.rig:
            if run_suite(args.suite, tcp,
                         ["--token", TOKEN, "--allow-motion", "--case", RIG_RUN_CASES],
                         RIG_CASES) != 0:
                failures.append(f"rig cases over TCP ({tcp})")
            return failures
        if run_suite(args.suite, tcp, ["--token", TOKEN], must_skip=ROLE_CASES) != 0:
            failures.append(f"suite over TCP ({tcp})")
        if run_suite(args.suite, unix, ["--case", UNIX_CASES]) != 0:
            failures.append(f"suite over the Unix socket ({unix})")
        return failures

    failures = with_mocapd(args.mocapd, rig, demo_runs)

    if not args.rig:
        # A server announcing a max_payload_size below the largest valid HELLO, so the case
        # checking that frames up to 16 MiB are accepted before WELCOME runs instead of skipping.
        with tempfile.TemporaryDirectory(prefix="mocap-conformance-cfg-") as name:
            config = pathlib.Path(name) / "mocapd.toml"
            config.write_text("[server]\nmax_frame_size = 1024\n")
            failures += with_mocapd(
                args.mocapd, ["--config", str(config)],
                lambda tcp, unix: [] if run_suite(
                    args.suite, tcp, ["--case", SMALL_LIMIT_CASES],
                    SMALL_LIMIT_CASES.split(",")) == 0
                else [f"suite with max_frame_size 1024 ({tcp})"])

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
            cases = ["--token", TOKEN, "--allow-motion", "--case", RIG_RUN_CASES] if args.rig else [
                "--case", CMU_CASES]
            must_pass = RIG_CASES if args.rig else ()
            failures += with_mocapd(
                args.mocapd, ["--config", str(config), *rig],
                lambda tcp, unix: [] if run_suite(args.suite, tcp, cases, must_pass) == 0
                else [f"suite on the CMU clip ({tcp})"])
    else:
        print(f"shared data absent ({data}): the CMU clip run is skipped", flush=True)

    if failures:
        print("FAILED: " + "; ".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
