#!/usr/bin/env python3
"""mocapd's [[dds]] output as a ROS 2 node receives it, read by another DDS implementation.

mocapd (Cyclone DDS) publishes a synthetic clip on rt/<ns>/joint_states and rt/tf; the Fast DDS
subscriber mocap-test-fastdds-sub (tests/dds/fastdds_subscriber.cpp, types registered by hand
from the ROS 2 message definitions, ROS 2's reader QoS) takes SAMPLES samples of each. Checked:

* names: the JointState names are the movable joints of `mocap urdf` (the skeleton's non-root
  rotation/translation dofs as `<bone>_<dof>`, computed here from GET_SKELETON as well);
* stamps: every sample of either topic is stamped start_wall + round(n * 1e9 / rate) ns for
  consecutive slots n (no sample lost, none repeated), with one stamp per slot on both topics;
* values: at the clip time of slot n (start_time + speed * n / rate, wrapped at the clip's end:
  docs/server.md "DDS output"), positions and velocities equal QUERY's dof_values (radians,
  metres) and every TF transform equals the one derived from QUERY's world_transforms (the
  root's world pose under world_frame, every other bone relative to its parent), to 1e-9;
* rate: mocapd's STATS rate is within 5 % of the configured rate, the samples arrived at it
  within 20 %, and its writers saw the subscriber matched.

The slot of the first sample is found by matching it against QUERY at every slot it can be (its
stamp minus the time mocapd was started bounds it): mocapd does not report when slot 0 was. The
later samples then have no freedom left: their slots follow from their stamps.

--part local: mocapd and the subscriber on this host (mocapd's default interface).
--part netns: mocapd in one network namespace, bound to its end of a veth pair through the
[[dds]] interface key, the subscriber in another; discovery is DDS's default multicast. Exits 77
(skipped) when network namespaces cannot be made (not root, no CAP_SYS_ADMIN, no `ip`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import xml.etree.ElementTree as ElementTree

SKIP = 77
RATE_HZ = 120.0
SPEED = 0.5
START_TIME = 0.25
SAMPLES = 360  # per topic: 3 s at 120 Hz
DISCOVERY_TIMEOUT_S = 20.0  # for matching; the whole subscriber run gets this plus the samples
STARTUP_TIMEOUT_S = 30.0
TOLERANCE = 1e-9
METRES_PER_INCH = 0.0254
NAMESPACE = "lab/dancer"
FRAME_ID = "dancer/base"
FRAME_PREFIX = "dancer/"
WORLD_FRAME = "map"


class TestFailure(Exception):
    pass


def check(condition: bool, message: str) -> None:
    if not condition:
        raise TestFailure(message)


def wait_for(condition, timeout_s: float, what: str, interval_s: float = 0.05):
    """Polls `condition` until it returns a true value (returned) or `timeout_s` passes."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise TestFailure(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(interval_s)


# ------------------------------------------------------------------------------ the clip

def ros_name(name: str) -> str:
    """docs/urdf.md "Names": bytes outside [A-Za-z0-9_] become '_', a leading digit gets '_'."""
    out = "".join(chr(b) if (chr(b).isascii() and (chr(b).isalnum() or b == 0x5F)) else "_"
                  for b in name.encode("utf-8"))
    if not out:
        return "_"
    return "_" + out if out[0].isdigit() else out


def ros_bone_names(bones) -> list[str]:
    names: list[str] = []
    for bone in bones:
        base = ros_name(bone["name"])
        candidate, suffix = base, 2
        while candidate in names:
            candidate, suffix = f"{base}_{suffix}", suffix + 1
        names.append(candidate)
    return names


def expected_joints(skeleton) -> list[tuple[str, int, int, str]]:
    """(name, bone, dof index, dof) of every non-root rotation/translation dof, channel order."""
    bone_names = ros_bone_names(skeleton["bones"])
    joints = []
    for b, bone in enumerate(skeleton["bones"]):
        if b == 0:
            continue  # the root's pose is TF's
        seen: dict[str, int] = {}
        for d, dof in enumerate(bone["dofs"]):
            if dof == "l":
                continue
            seen[dof] = seen.get(dof, 0) + 1
            name = f"{bone_names[b]}_{dof}" + (f"_{seen[dof]}" if seen[dof] > 1 else "")
            joints.append((name, b, d, dof))
    return joints


def urdf_movable_joints(mocap: str, asf: pathlib.Path) -> list[str]:
    urdf = subprocess.run([mocap, "urdf", str(asf)], check=True, capture_output=True, text=True,
                          timeout=60).stdout
    return [joint.get("name") for joint in ElementTree.fromstring(urdf).iter("joint")
            if joint.get("type") in ("revolute", "continuous", "prismatic")]


# ------------------------------------------------------------------------------ quaternions

def q_multiply(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def q_conjugate(q):
    return (-q[0], -q[1], -q[2], q[3])


def q_rotate(q, v):
    x, y, z, _ = q_multiply(q_multiply(q, (v[0], v[1], v[2], 0.0)), q_conjugate(q))
    return (x, y, z)


def q_normalize(q):
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def rotation_difference(a, b) -> float:
    """Component-wise distance of two unit quaternions, q and -q being one rotation."""
    return min(max(abs(x - y) for x, y in zip(a, b)), max(abs(x + y) for x, y in zip(a, b)))


# ------------------------------------------------------------------------------ processes

class Topology:
    """Where mocapd and the subscriber run: this host, or two namespaces joined by a veth pair."""

    def __init__(self, part: str, work: pathlib.Path):
        self.part = part
        self.work = work
        self.namespaces: list[str] = []
        self.interface = ""
        tag = os.getpid()
        if part == "netns":
            try:
                self._make_namespaces(tag)
            except BaseException:
                self.close()
                raise
        elif not self._host_has_multicast_interface():
            print("SKIP: no multicast-capable network interface is up on this host (DDS "
                  "discovery needs one; --part netns makes its own)")
            raise SystemExit(SKIP)

    @staticmethod
    def _host_has_multicast_interface() -> bool:
        """Some interface other than loopback is up with IFF_MULTICAST (Linux's lo has none)."""
        for flags in pathlib.Path("/sys/class/net").glob("*/flags"):
            value = int(flags.read_text(), 16)
            if flags.parent.name != "lo" and value & 0x1 and value & 0x1000:
                return True
        return False

    @staticmethod
    def remove_stale_namespaces() -> None:
        """Namespaces of runs that were killed (a ctest timeout) before their clean-up."""
        listing = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
        for line in listing.stdout.splitlines():
            name = line.split()[0] if line.split() else ""
            owner = name.rsplit("-", 1)[-1]
            if (name.startswith(("mocap-dds-pub-", "mocap-dds-sub-")) and owner.isdigit()
                    and not pathlib.Path(f"/proc/{owner}").exists()):
                subprocess.run(["ip", "netns", "delete", name], capture_output=True)

    def _make_namespaces(self, tag: int) -> None:
        if shutil.which("ip") is None:
            raise SystemExit(self._skip("no `ip` command (iproute2)"))
        self.remove_stale_namespaces()
        publisher, subscriber = f"mocap-dds-pub-{tag}", f"mocap-dds-sub-{tag}"
        probe = subprocess.run(["ip", "netns", "add", publisher], capture_output=True, text=True)
        if probe.returncode != 0:
            raise SystemExit(self._skip(f"`ip netns add` is not permitted here: "
                                        f"{probe.stderr.strip()}"))
        self.namespaces.append(publisher)
        self._ip("netns", "add", subscriber)
        self.namespaces.append(subscriber)
        octet = tag % 250 + 1
        pub_if, sub_if = f"mdp{tag % 100000}", f"mds{tag % 100000}"
        # A decoy in mocapd's namespace, made first so that it comes first in the interface list:
        # multicast-capable and up, it is where DDS would go without the [[dds]] interface key,
        # and nothing listens there.
        # (A veth pair with both ends there: the dummy link type needs a module a host may lack.)
        decoy, decoy_peer = f"mdx{tag % 100000}", f"mdy{tag % 100000}"
        self._ip("link", "add", decoy, "type", "veth", "peer", "name", decoy_peer)
        for end in (decoy, decoy_peer):
            self._ip("link", "set", end, "netns", publisher)
            self._ip("-n", publisher, "link", "set", end, "multicast", "on")
            self._ip("-n", publisher, "link", "set", end, "up")
        self._ip("-n", publisher, "addr", "add", f"10.201.{octet}.1/24", "dev", decoy)
        self._ip("link", "add", pub_if, "type", "veth", "peer", "name", sub_if)
        for namespace, interface, host in ((publisher, pub_if, 1), (subscriber, sub_if, 2)):
            self._ip("link", "set", interface, "netns", namespace)
            self._ip("-n", namespace, "addr", "add", f"10.200.{octet}.{host}/24", "dev", interface)
            self._ip("-n", namespace, "link", "set", interface, "multicast", "on")
            self._ip("-n", namespace, "link", "set", interface, "up")
            self._ip("-n", namespace, "link", "set", "lo", "up")
            # SPDP goes to 239.255.0.1: without a default route multicast needs its own.
            self._ip("-n", namespace, "route", "add", "224.0.0.0/4", "dev", interface)
        self.interface = pub_if
        self.publisher_address = f"10.200.{octet}.1"
        self.publisher_ns, self.subscriber_ns = publisher, subscriber
        print(f"network namespaces {publisher} (mocapd, {pub_if} 10.200.{octet}.1, decoy "
              f"{decoy} 10.201.{octet}.1) and {subscriber} (subscriber, {sub_if} "
              f"10.200.{octet}.2)")

    @staticmethod
    def _skip(reason: str) -> int:
        print(f"SKIP: the multi-host part needs network namespaces: {reason}")
        return SKIP

    @staticmethod
    def _ip(*args: str) -> None:
        result = subprocess.run(["ip", *args], capture_output=True, text=True)
        if result.returncode != 0:
            raise TestFailure(f"ip {' '.join(args)} failed: {result.stderr.strip()}")

    def publisher_command(self, command: list[str]) -> list[str]:
        return ["ip", "netns", "exec", self.publisher_ns, *command] if self.namespaces else command

    def subscriber_command(self, command: list[str]) -> list[str]:
        return ["ip", "netns", "exec", self.subscriber_ns, *command] if self.namespaces else command

    def listen_address(self) -> str:
        # A Unix socket reaches a daemon in another network namespace through the file system.
        return f"unix:{self.work / 'mocapd.sock'}" if self.namespaces else "127.0.0.1:0"

    def close(self) -> None:
        for namespace in reversed(self.namespaces):  # deleting one deletes its veth end too
            subprocess.run(["ip", "netns", "delete", namespace], capture_output=True)
        self.namespaces.clear()


class Mocapd:
    def __init__(self, binary: str, config: pathlib.Path, topology: Topology,
                 work: pathlib.Path, extra_args: tuple[str, ...] = ()):
        self.port_file = work / "port"
        self.log_path = work / "mocapd.log"
        self._log = open(self.log_path, "w+b")
        self.launched_ns = time.time_ns()
        self.process = subprocess.Popen(
            topology.publisher_command([binary, "--listen", topology.listen_address(),
                                        "--port-file", str(self.port_file),
                                        "--config", str(config), "--log-level", "info",
                                        *extra_args]),
            stdout=self._log, stderr=subprocess.STDOUT)

        def started():
            if self.process.poll() is not None:
                raise TestFailure(f"mocapd exited with {self.process.returncode}:\n{self.log()}")
            return self.port_file.exists() and self.port_file.read_text().strip()

        self.address = wait_for(started, STARTUP_TIMEOUT_S, "mocapd's port file").split()[0]

    def log(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors="replace")

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()


class Subscriber:
    """mocap-test-fastdds-sub, its JSON lines read as they come with their arrival times."""

    @staticmethod
    def _environment() -> dict[str, str]:
        """Under ASan (CI's second stage): Debian's libfastrtps 2.9 frees its statistics readers
        with a sized delete of the wrong size (new-delete-type-mismatch inside
        DataReader deletion), a bug of the library, not of this program. Only that check is
        turned off, and only for the subscriber; mocapd keeps every check."""
        env = dict(os.environ)
        options = [env["ASAN_OPTIONS"]] if env.get("ASAN_OPTIONS") else []
        env["ASAN_OPTIONS"] = ":".join(options + ["new_delete_type_mismatch=0"])
        return env

    def __init__(self, command: list[str]):
        self.lines: list[tuple[float, dict]] = []
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                        text=True, env=self._environment())
        self._stderr = ""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._errors = threading.Thread(target=self._read_errors, daemon=True)
        self._reader.start()
        self._errors.start()

    def _read(self) -> None:
        assert self.process.stdout is not None
        for line in self.process.stdout:
            self.lines.append((time.monotonic(), json.loads(line)))

    def _read_errors(self) -> None:
        assert self.process.stderr is not None
        self._stderr = self.process.stderr.read()

    def wait(self, timeout_s: float) -> tuple[int, str]:
        try:
            self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self._reader.join(10)
        self._errors.join(10)
        return self.process.returncode, self._stderr

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


# ------------------------------------------------------------------------------ the checks

class Expectation:
    """What mocapd must publish at a slot, from its QUERY answers."""

    def __init__(self, client, clip: dict, skeleton: dict):
        self.client = client
        self.clip = clip
        self.skeleton = skeleton
        self.joints = expected_joints(skeleton)
        self.frames = [FRAME_PREFIX + name for name in ros_bone_names(skeleton["bones"])]
        self.angle_scale = math.pi / 180.0 if skeleton["angle_unit"] == "degrees" else 1.0
        self.length_scale = METRES_PER_INCH / skeleton["length_unit"]
        self.first_value = []  # per bone, where its dofs start in a dof_values pose
        at = 0
        for bone in skeleton["bones"]:
            self.first_value.append(at)
            at += 2 * len(bone["dofs"])  # values then rates

    def clip_time(self, slot: int) -> float:
        """docs/server.md "DDS output": start_time + speed * n / rate, raw mode wraps."""
        t = START_TIME + SPEED * (slot / RATE_HZ)
        duration = self.clip["duration_s"]
        return math.fmod(t, duration) if duration > 0 else 0.0

    def poses(self, slots: list[int]) -> dict[int, dict]:
        """Per slot: expected JointState positions/velocities and TF transforms."""
        out: dict[int, dict] = {}
        for begin in range(0, len(slots), 400):  # a few MiB per POSES answer at most
            batch = slots[begin:begin + 400]
            times = [self.clip_time(slot) for slot in batch]
            dofs = self.client.query(self.clip["name"], times, mode="raw", kind="dof_values",
                                     velocities=True)
            world = self.client.query(self.clip["name"], times, mode="raw",
                                      kind="world_transforms", velocities=True)
            check(dofs["clip_times"] == times and world["clip_times"] == times,
                  f"QUERY sampled other times than asked: {dofs['clip_times'][:3]}...")
            per_dofs = len(dofs["values"]) // len(times)
            per_world = len(world["values"]) // len(times)
            for i, slot in enumerate(batch):
                out[slot] = {
                    "time": times[i],
                    **self._joint_state(dofs["values"][i * per_dofs:(i + 1) * per_dofs]),
                    "transforms": self._transforms(
                        world["values"][i * per_world:(i + 1) * per_world]),
                }
        return out

    def _joint_state(self, values: list[float]) -> dict:
        positions, velocities = [], []
        for _, bone, dof_index, dof in self.joints:
            channels = len(self.skeleton["bones"][bone]["dofs"])
            scale = self.angle_scale if dof.startswith("r") else self.length_scale
            at = self.first_value[bone] + dof_index
            positions.append(values[at] * scale)
            velocities.append(values[at + channels] * scale)
        return {"positions": positions, "velocities": velocities}

    def _transforms(self, values: list[float]) -> list[dict]:
        """world_transforms with rates: per bone qx qy qz qw x y z, then their rates."""
        def pose(bone):
            v = values[14 * bone:14 * bone + 7]
            return tuple(v[0:4]), tuple(v[4:7])

        transforms = []
        for b, bone in enumerate(self.skeleton["bones"]):
            rotation, origin = pose(b)
            parent = bone["parent"]
            if parent >= 0:
                parent_rotation, parent_origin = pose(parent)
                to_parent = q_conjugate(parent_rotation)
                origin = q_rotate(to_parent, tuple(o - p for o, p in zip(origin, parent_origin)))
                rotation = q_multiply(to_parent, rotation)
            transforms.append({
                "frame_id": WORLD_FRAME if parent < 0 else self.frames[parent],
                "child_frame_id": self.frames[b],
                "translation": [c * self.length_scale for c in origin],
                "rotation": list(q_normalize(rotation)),
            })
        return transforms


def stamp_ns(stamp: dict) -> int:
    return stamp["sec"] * 1_000_000_000 + stamp["nanosec"]


def slot_stamp(start_wall_ns: int, slot: int) -> int:
    """TimedOutputLoop::wall_time: integer nanoseconds from slot 0, rounded."""
    return start_wall_ns + round(slot * 1_000_000_000 / RATE_HZ)


def sample_differences(sample_js: dict, sample_tf: dict, expected: dict) -> tuple[float, ...]:
    """Largest |published - expected| of positions, velocities, translations and rotations
    (infinite where the counts differ)."""
    if (len(sample_js["positions"]) != len(expected["positions"])
            or len(sample_js["velocities"]) != len(expected["velocities"])
            or len(sample_tf["transforms"]) != len(expected["transforms"])):
        return (math.inf,) * 4
    positions = max((abs(a - b) for a, b in zip(sample_js["positions"], expected["positions"])),
                    default=0.0)
    velocities = max((abs(a - b) for a, b in zip(sample_js["velocities"],
                                                 expected["velocities"])), default=0.0)
    translation = rotation = 0.0
    for got, want in zip(sample_tf["transforms"], expected["transforms"]):
        translation = max(translation, max(abs(a - b) for a, b in
                                           zip(got["translation"], want["translation"])))
        rotation = max(rotation, rotation_difference(got["rotation"], want["rotation"]))
    return positions, velocities, translation, rotation


def explain_mismatch(expectation: Expectation, sample_js: dict, sample_tf: dict,
                     most: int) -> str:
    """Which slots each part of a sample that matches no slot is closest to, over two clip
    durations beyond the slots it could be: one slot outside the bound says the bound is wrong,
    different slots for different parts a sample put together from several, none a sample that
    is not this clip's."""
    span = most + 2 * math.ceil(expectation.clip["duration_s"] * RATE_HZ / SPEED) + 2
    expected = expectation.poses(list(range(0, span + 1)))
    parts = ("positions", "velocities", "translations", "rotations")
    closest = []
    for index, part in enumerate(parts):
        slot = min(expected, key=lambda s: sample_differences(sample_js, sample_tf,
                                                              expected[s])[index])
        difference = sample_differences(sample_js, sample_tf, expected[slot])[index]
        closest.append(f"{part} slot {slot} ({difference:.3g})")
    return "closest slots in 0.." + str(span) + " per part: " + ", ".join(closest)


def find_first_slot(expectation: Expectation, sample_js: dict, sample_tf: dict,
                    launched_ns: int) -> int:
    """The slot of the first sample: slot 0 came after mocapd was launched, so the first stamp
    S is slot n <= (S - launch) * rate. The one whose pose QUERY gives (to 1e-9) is it; several
    can only match when their clip times are one (a whole number of clip durations apart)."""
    first = stamp_ns(sample_js["stamp"])
    most = max(0, math.ceil((first - launched_ns) * RATE_HZ / 1e9)) + 1
    candidates = list(range(0, most + 1))
    expected = expectation.poses(candidates)
    matches = [slot for slot in candidates
               if max(sample_differences(sample_js, sample_tf, expected[slot])) <= TOLERANCE]
    if not matches:
        raise TestFailure(
            f"the first sample (stamp {first} ns, {(first - launched_ns) / 1e9:.3f} s after mocapd "
            f"was launched) matches the QUERY pose of no slot 0..{most} (clip times "
            f"{expectation.clip_time(0)}..{expectation.clip_time(most)}); "
            + explain_mismatch(expectation, sample_js, sample_tf, most))
    times = {round(expected[slot]["time"], 9) for slot in matches}
    check(len(times) == 1, f"the first sample matches slots {matches} at different clip times "
                           f"{sorted(times)}: the clip is too regular to place it")
    return matches[-1]


def samples_of(lines, topic: str) -> list[tuple[float, dict]]:
    return [(arrival, line) for arrival, line in lines
            if "event" not in line and line["topic"] == topic]


def verify(lines, expectation: Expectation, launched_ns: int, urdf_joints: list[str],
           stats: dict) -> None:
    js_topic = f"rt/{NAMESPACE}/joint_states"
    joint_states, tfs = samples_of(lines, js_topic), samples_of(lines, "rt/tf")
    done = [line for _, line in lines if line.get("event") == "done"]
    check(len(joint_states) == SAMPLES and len(tfs) == SAMPLES,
          f"expected {SAMPLES} samples per topic, got {len(joint_states)} on {js_topic} and "
          f"{len(tfs)} on rt/tf")
    check(done and all(t["matched_publishers"] >= 1 and t["rejected_samples"] == 0
                       for t in done[0]["topics"].values()),
          f"subscriber summary: {done}")

    # Names: mocap urdf's movable joints, and <bone>_<dof> from GET_SKELETON.
    names = [name for name, *_ in expectation.joints]
    for _, sample in joint_states:
        check(sample["names"] == names,
              f"JointState names {sample['names'][:6]}... are not the skeleton's "
              f"<bone>_<dof> {names[:6]}...")
    check(sorted(names) == sorted(urdf_joints),
          f"JointState names differ from mocap urdf's movable joints: only in JointState "
          f"{sorted(set(names) - set(urdf_joints))}, only in the URDF "
          f"{sorted(set(urdf_joints) - set(names))}")
    check(all(s["frame_id"] == FRAME_ID and not s["efforts"] for _, s in joint_states),
          f"JointState frame_id/effort: {joint_states[0][1]['frame_id']!r}, "
          f"{joint_states[0][1]['efforts'][:3]}")

    # Stamps: one per slot, the same on both topics, consecutive slots only.
    tf_by_stamp: dict[int, dict] = {}
    for _, sample in tfs:
        stamps = {stamp_ns(t["stamp"]) for t in sample["transforms"]}
        check(len(stamps) == 1, f"a TFMessage carries several stamps: {sorted(stamps)}")
        tf_by_stamp[stamps.pop()] = sample
    js_by_stamp = {stamp_ns(s["stamp"]): s for _, s in joint_states}
    check(len(js_by_stamp) == SAMPLES and len(tf_by_stamp) == SAMPLES,
          f"repeated stamps: {SAMPLES - len(js_by_stamp)} on {js_topic}, "
          f"{SAMPLES - len(tf_by_stamp)} on rt/tf")
    common = sorted(set(js_by_stamp) & set(tf_by_stamp))
    check(common, "no stamp appears on both topics")
    first_slot = find_first_slot(expectation, js_by_stamp[common[0]], tf_by_stamp[common[0]],
                                 launched_ns)
    start_wall = common[0] - round(first_slot * 1e9 / RATE_HZ)
    print(f"first common stamp {common[0]} ns is slot {first_slot} (clip time "
          f"{expectation.clip_time(first_slot):.6f} s); slot 0 was at {start_wall} ns, "
          f"{(start_wall - launched_ns) / 1e9:.3f} s after mocapd was launched")

    def slot_of(stamp: int) -> int:
        slot = round((stamp - start_wall) * RATE_HZ / 1e9)
        check(abs(stamp - slot_stamp(start_wall, slot)) <= 1,
              f"stamp {stamp} ns is not on a slot of a {RATE_HZ} Hz clock from {start_wall} ns "
              f"(slot {slot} would be {slot_stamp(start_wall, slot)} ns)")
        return slot

    # In arrival order, each sample must be the next slot: none lost, none out of order.
    lost = 0
    for topic, stamps in ((js_topic, [stamp_ns(s["stamp"]) for _, s in joint_states]),
                          ("rt/tf", [stamp_ns(s["transforms"][0]["stamp"]) for _, s in tfs])):
        slots = [slot_of(stamp) for stamp in stamps]
        gaps = [(a, b) for a, b in zip(slots, slots[1:]) if b != a + 1]
        lost += sum(max(0, b - a - 1) for a, b in gaps)
        check(not gaps, f"{topic}: consecutive samples are not consecutive slots: {gaps[:5]} "
                        f"(mocapd STATS slots_skipped {stats.get('dds.0.slots_skipped')})")

    # Values at each slot's clip time.
    slots = {stamp: slot_of(stamp) for stamp in common}
    expected = expectation.poses(sorted(slots.values()))
    worst = [0.0, 0.0, 0.0, 0.0]
    for stamp, slot in slots.items():
        js, tf, want = js_by_stamp[stamp], tf_by_stamp[stamp], expected[slot]
        frames = [(t["frame_id"], t["child_frame_id"]) for t in tf["transforms"]]
        check(frames == [(t["frame_id"], t["child_frame_id"]) for t in want["transforms"]],
              f"TF frames {frames[:4]}... are not world_frame/frame_prefix + bone names "
              f"{[(t['frame_id'], t['child_frame_id']) for t in want['transforms']][:4]}...")
        differences = sample_differences(js, tf, want)
        worst = [max(w, d) for w, d in zip(worst, differences)]
        check(max(differences) <= TOLERANCE,
              f"slot {slot} (clip time {want['time']}): differences from QUERY "
              f"(positions, velocities, translation m, rotation) {differences} exceed "
              f"{TOLERANCE}")

    # Rate: mocapd's own measure, and the arrivals here.
    rate = stats.get("dds.0.rate_mhz", 0) / 1000.0
    check(abs(rate - RATE_HZ) <= 0.05 * RATE_HZ, f"mocapd STATS dds.0.rate_mhz says {rate} Hz")
    arrivals = [arrival for arrival, _ in joint_states]
    received_rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
    check(abs(received_rate - RATE_HZ) <= 0.2 * RATE_HZ,
          f"samples arrived at {received_rate:.1f} Hz, not {RATE_HZ}")
    print(f"OK: {SAMPLES} samples per topic ({len(common)} slots on both), {lost} lost, "
          f"{len(names)} joints, {len(expectation.frames)} transforms per TFMessage; "
          f"max differences from QUERY: positions {worst[0]:.3g} rad|m, velocities "
          f"{worst[1]:.3g}, translation {worst[2]:.3g} m, rotation {worst[3]:.3g}; "
          f"rate {rate:.3f} Hz (mocapd), {received_rate:.2f} Hz received")


# ------------------------------------------------------------------------------ the run

def write_config(work: pathlib.Path, clip_dir: pathlib.Path, domain: int, interface: str,
                 with_dds: bool = True) -> pathlib.Path:
    config = work / "mocapd.toml"
    lines = [
        "[[clip]]", 'name = "dancer"', f'skeleton = "{clip_dir / "synth.asf"}"',
        f'motion = "{clip_dir / "synth_run.amc"}"', "",
    ]
    if not with_dds:  # the clip alone (tests/bench/dds_fanout.py's own-protocol runs)
        config.write_text("\n".join(lines) + "\n")
        return config
    lines += [
        "[[dds]]", 'clip = "dancer"', 'mode = "raw"', f"rate_hz = {RATE_HZ}",
        f"speed = {SPEED}", f"start_time = {START_TIME}", f"domain_id = {domain}",
        f'namespace = "{NAMESPACE}"', f'frame_id = "{FRAME_ID}"',
        f'frame_prefix = "{FRAME_PREFIX}"', f'world_frame = "{WORLD_FRAME}"',
    ]
    if interface:
        lines.append(f'interface = "{interface}"')
    config.write_text("\n".join(lines) + "\n")
    return config


def run(args, work: pathlib.Path) -> None:
    sys.path.insert(0, args.python_client)
    from mocap_client import Client  # noqa: E402 (the path comes from the command line)

    clip_dir = work / "clip"
    subprocess.run([args.mocap, "synth", "--out", str(clip_dir), "--kind", "run", "--seconds",
                    "3"], check=True, capture_output=True, timeout=120)
    urdf_joints = urdf_movable_joints(args.mocap, clip_dir / "synth.asf")
    # One domain per run, so concurrent runs on one network do not see each other.
    domain = os.getpid() % 232 + 1
    daemon = subscriber = topology = None
    try:
        topology = Topology(args.part, work)
        config = write_config(work, clip_dir, domain, topology.interface)
        daemon = Mocapd(args.mocapd, config, topology, work)
        with Client(daemon.address) as client:
            wait_for(lambda: client.stats().get("dds.0.running") == 1, STARTUP_TIMEOUT_S,
                     "mocapd's STATS dds.0.running = 1")
            clip = next(c for c in client.list_clips() if c["name"] == "dancer")
            expectation = Expectation(client, clip, client.get_skeleton("dancer"))
            subscriber = Subscriber(topology.subscriber_command([
                args.subscriber, "--domain", str(domain), "--topics", "joint_states,tf",
                "--namespace", NAMESPACE, "--samples", str(SAMPLES),
                "--timeout", str(DISCOVERY_TIMEOUT_S + 2 * SAMPLES / RATE_HZ)]))
            # While it runs mocapd's writers must see it (STATS updates once a second).
            def matched_or_exited():
                stats = client.stats()
                if (stats.get("dds.0.joint_states.matched_subscribers", 0) >= 1
                        and stats.get("dds.0.tf.matched_subscribers", 0) >= 1):
                    return "matched"
                return "exited" if subscriber.process.poll() is not None else None

            try:
                matched = wait_for(matched_or_exited, DISCOVERY_TIMEOUT_S + 5,
                                   "mocapd's STATS to show the subscriber matched", 0.2)
            except TestFailure as failure:
                dds_stats = {k: v for k, v in client.stats().items() if k.startswith("dds.")}
                raise TestFailure(f"{failure}; STATS {dds_stats}; the subscriber printed "
                                  f"{[line for _, line in subscriber.lines][:4]}; mocapd log:\n"
                                  f"{daemon.log()}") from None
            code, errors = subscriber.wait(DISCOVERY_TIMEOUT_S + 30)
            check(code == 0, f"mocap-test-fastdds-sub exited with {code}:\n{errors}\n"
                             f"mocapd log:\n{daemon.log()}")
            check(matched == "matched", "the subscriber finished before mocapd's STATS showed "
                                        "both topics matched")
            stats = client.stats()
            print(f"subscriber: {[line for _, line in subscriber.lines if 'event' in line]}")
            try:
                verify(subscriber.lines, expectation, daemon.launched_ns, urdf_joints, stats)
            except TestFailure as failure:
                kept = pathlib.Path(tempfile.gettempdir()) / (
                    f"mocap-dds-test-{args.part}-{os.getpid()}.jsonl")
                kept.write_text("".join(json.dumps(line) + "\n" for _, line in subscriber.lines))
                raise TestFailure(f"{failure} (the subscriber's output is kept in {kept}, "
                                  f"launched at {daemon.launched_ns} ns)") from None
    finally:
        if subscriber is not None:
            subscriber.kill()
        if daemon is not None:
            daemon.stop()
        if topology is not None:
            topology.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=["local", "netns"], required=True)
    parser.add_argument("--mocapd", required=True)
    parser.add_argument("--mocap", required=True)
    parser.add_argument("--subscriber", required=True)
    parser.add_argument("--python-client", required=True)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="mocap-dds-test-") as work:
        try:
            run(args, pathlib.Path(work))
        except TestFailure as failure:
            print(f"FAIL ({args.part}): {failure}")
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
