#!/usr/bin/env python3
"""DDS fan-out past one machine: mocapd's [[dds]] output to 1, 8 and 32 ROS 2 subscribers in
another network namespace, against the same subscribers over mocapd's own protocol.

mocapd runs in one network namespace and publishes the synthetic run (31 bones) at 120 Hz on
rt/<ns>/joint_states and rt/tf (tests/dds/test_ros2_interop.py sets the namespaces up, with the
same veth pair and multicast discovery). N subscribers run in the other namespace:

* dds-unicast: N Fast DDS subscribers (tests/dds/fastdds_subscriber.cpp, one participant each,
  ROS 2's reader QoS) with Fast DDS's default locators, so mocapd's writers send every sample to
  each reader's own unicast address;
* dds-multicast: the same, each reader also announcing a multicast locator (one group), so that
  a writer can send a sample once for all of them;
* protocol: N `mocapctl stream` clients over TCP, each one SUBSCRIBE of world transforms with
  velocities at 120 Hz (the content of one TFMessage plus the rates JointState carries).

Per run: mocapd's CPU time (every thread's /proc/PID/task/*/schedstat) over a WINDOW-second window that
starts once every subscriber is matched (DDS) or connected (protocol), as a share of one core;
for DDS also the samples lost (a missing slot between consecutive stamps of one reader) and the
latency from a sample's stamp to its receipt (both clocks are this host's CLOCK_REALTIME; the
stamp is the slot's nominal time, so the figure includes mocapd's wake-up delay). The cost per
subscriber is (CPU(N) - CPU(0)) / N for each transport, CPU(0) being the same mocapd with no
subscriber, and overall the least-squares slope of CPU over N (0 included).

  sudo tests/bench/dds_fanout.py [--build DIR] [--subscribers 1,8,32] [--window S] [--json FILE]

Needs root (network namespaces) and a build with MOCAP_WITH_DDS and Fast DDS. Not run in CI: it
takes about 4 minutes and wants the machine to itself.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "dds"))
import test_ros2_interop as interop  # noqa: E402  (Topology, Mocapd, Subscriber, config)

RATE_HZ = interop.RATE_HZ
MULTICAST = "239.255.42.7:7911"


def cpu_seconds(pid: int) -> float:
    """On-CPU time of every thread of `pid` so far (schedstat: nanoseconds, where /proc/PID/stat
    counts 10 ms ticks). Threads that ended are not counted: mocapd's live for the whole run."""
    total = 0
    for task in pathlib.Path(f"/proc/{pid}/task").iterdir():
        try:
            total += int((task / "schedstat").read_text().split()[0])
        except (FileNotFoundError, ProcessLookupError):
            pass
    return total / 1e9


def percentile(values: list[float], fraction: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(fraction * len(ordered)))] if ordered else 0.0


class Run:
    def __init__(self, args, work: pathlib.Path, clip_dir: pathlib.Path, transport: str,
                 count: int):
        self.args, self.work, self.transport, self.count = args, work, transport, count
        self.domain = (os.getpid() + count + len(transport)) % 232 + 1
        self.topology = interop.Topology("netns", work)
        with_dds = transport != "protocol"
        config = interop.write_config(work, clip_dir, self.domain, self.topology.interface,
                                      with_dds)
        listen = ("--listen", f"{self.topology.publisher_address}:0", "--auth-token", "bench")
        self.daemon = interop.Mocapd(str(args.build / "bin/mocapd"), config, self.topology,
                                     work, listen)
        self.pid = self.daemon.process.pid
        self.subscribers: list = []
        self.tcp_clients: list[subprocess.Popen] = []

    def tcp_address(self) -> str:
        return self.daemon.port_file.read_text().split()[1]

    def start_subscribers(self, samples: int) -> None:
        sub = str(self.args.build / "bin/mocap-test-fastdds-sub")
        for _ in range(self.count):
            if self.transport == "protocol":
                command = [str(self.args.build / "bin/mocapctl"), "--server",
                           self.tcp_address(), "stream", "dancer", "--rate", str(RATE_HZ),
                           "--kind", "world_transforms", "--velocities", "--repeat",
                           "--seconds", str(samples / RATE_HZ + 30), "--format", "text"]
                self.tcp_clients.append(subprocess.Popen(
                    self.topology.subscriber_command(command), stdout=subprocess.DEVNULL,
                    stderr=subprocess.PIPE, text=True))
                continue
            command = [sub, "--domain", str(self.domain), "--topics", "joint_states,tf",
                       "--namespace", interop.NAMESPACE, "--samples", str(samples),
                       "--timeout", str(samples / RATE_HZ + 60), "--output", "timing"]
            if self.transport == "dds-multicast":
                command += ["--multicast", MULTICAST]
            self.subscribers.append(interop.Subscriber(self.topology.subscriber_command(command)))

    def wait_ready(self, client) -> None:
        def ready():
            stats = client.stats()
            if self.transport == "protocol":
                return stats.get("subscriptions_active", 0) >= self.count
            return (stats.get("dds.0.joint_states.matched_subscribers", 0) >= self.count
                    and stats.get("dds.0.tf.matched_subscribers", 0) >= self.count)
        interop.wait_for(ready, 120, f"{self.count} {self.transport} subscribers", 0.25)

    def measure(self, client) -> dict:
        before_wall, before_cpu = time.monotonic(), cpu_seconds(self.pid)
        time.sleep(self.args.window)
        cpu = (cpu_seconds(self.pid) - before_cpu) / (time.monotonic() - before_wall)
        stats = client.stats()
        return {"cpu_share": cpu, "slots_skipped": stats.get("dds.0.slots_skipped", 0),
                "frames_dropped": stats.get("frames_dropped", 0)}

    def collect(self) -> dict:
        """Per DDS run: samples, lost slots and stamp-to-receipt latencies of every reader."""
        latencies: list[float] = []
        lost = received = failed = 0
        period_ns = 1e9 / RATE_HZ
        for subscriber in self.subscribers:
            code, errors = subscriber.wait(120)
            done = [line for _, line in subscriber.lines if line.get("event") == "done"]
            if code != 0 or not done:
                failed += 1
                print(f"  subscriber exit {code}: {errors.strip()[-300:]}")
                continue
            for topic in done[0]["topics"].values():
                stamps, arrivals = topic["stamps_ns"], topic["received_ns"]
                received += len(stamps)
                lost += sum(max(0, round((b - a) / period_ns) - 1)
                            for a, b in zip(stamps, stamps[1:]))
                latencies += [(r - s) / 1e6 for s, r in zip(stamps, arrivals)]
        return {"samples": received, "lost": lost, "failed_subscribers": failed,
                "latency_ms_p50": statistics.median(latencies) if latencies else None,
                "latency_ms_p99": percentile(latencies, 0.99) if latencies else None,
                "latency_ms_max": max(latencies) if latencies else None}

    def close(self) -> None:
        for subscriber in self.subscribers:
            subscriber.kill()
        for client in self.tcp_clients:
            if client.poll() is None:
                client.kill()
            client.wait()
        self.daemon.stop()
        self.topology.close()


def one_run(args, clip_dir: pathlib.Path, transport: str, count: int) -> dict:
    from mocap_client import Client
    with tempfile.TemporaryDirectory(prefix="mocap-dds-bench-") as work:
        run = Run(args, pathlib.Path(work), clip_dir, transport, count)
        try:
            with Client(run.daemon.address) as client:
                if transport != "protocol":
                    interop.wait_for(lambda: client.stats().get("dds.0.running") == 1, 30,
                                     "dds.0.running")
                # Enough samples to cover discovery of the others and the whole window.
                samples = int((args.window + 20) * RATE_HZ)
                run.start_subscribers(samples)
                if count:
                    run.wait_ready(client)
                result = {"transport": transport, "subscribers": count, **run.measure(client)}
                if count and transport != "protocol":
                    result.update(run.collect())
                return result
        finally:
            run.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", type=pathlib.Path, default=pathlib.Path("build"))
    parser.add_argument("--subscribers", default="1,8,32")
    parser.add_argument("--window", type=float, default=10.0)
    parser.add_argument("--transports", default="dds-unicast,dds-multicast,protocol")
    parser.add_argument("--json", type=pathlib.Path)
    args = parser.parse_args()
    args.build = args.build.resolve()
    sys.path.insert(0, str(HERE.parent.parent / "clients/python"))
    counts = [0] + [int(n) for n in args.subscribers.split(",")]
    results = []
    with tempfile.TemporaryDirectory(prefix="mocap-dds-bench-clip-") as clip_root:
        clip_dir = pathlib.Path(clip_root) / "clip"
        subprocess.run([str(args.build / "bin/mocap"), "synth", "--out", str(clip_dir), "--kind",
                        "run", "--seconds", "3"], check=True, capture_output=True)
        for transport in args.transports.split(","):
            for count in counts:
                result = one_run(args, clip_dir, transport, count)
                results.append(result)
                print(json.dumps(result), flush=True)
    print("\ntransport       subs  mocapd CPU  per extra subscriber  lost  p50 ms  p99 ms"
          "  mocapd skipped/dropped")
    for transport in args.transports.split(","):
        rows = [r for r in results if r["transport"] == transport]
        idle = rows[0]["cpu_share"]
        for row in rows:
            extra = ((row["cpu_share"] - idle) / row["subscribers"] * 100
                     if row["subscribers"] else 0.0)
            lat = (f"{row['latency_ms_p50']:6.2f}  {row['latency_ms_p99']:6.2f}"
                   if row.get("latency_ms_p50") is not None else "     -       -")
            print(f"{transport:14s} {row['subscribers']:5d}  {row['cpu_share'] * 100:8.2f} %  "
                  f"{extra:17.3f} %  {row.get('lost', '-'):>4}  {lat}  "
                  f"{row['slots_skipped']}/{row['frames_dropped']}")
    print("\nper subscriber (least-squares slope of mocapd CPU over the subscriber counts):")
    for transport in args.transports.split(","):
        rows = [r for r in results if r["transport"] == transport]
        xs = [r["subscribers"] for r in rows]
        ys = [r["cpu_share"] * 100 for r in rows]
        mean_x, mean_y = sum(xs) / len(xs), sum(ys) / len(ys)
        slope = (sum((x - mean_x) * (y - mean_y) for x, y in zip(xs, ys))
                 / max(1e-12, sum((x - mean_x) ** 2 for x in xs)))
        print(f"  {transport:14s} {slope:.3f} % of a core ({slope * 10:.2f} ms of CPU per second)")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
