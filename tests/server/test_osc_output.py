"""mocapd's [[osc]] output received by an independent OSC implementation (python3-liblo): a real
mocapd sends the demo clip at 120 Hz over UDP, the dof values of two bones under another prefix
over UDP, and the world transforms over TCP. Checked: every address and type tag, bundle
timetags on the wall clock and 1/120 s apart, the clip time, the values against a QUERY of the
same clip time over the protocol (clients/python), no bundle or message lost on loopback over
5 s, and the STATS counters.

    test_osc_output.py --mocapd PATH --mocap PATH --mocapctl PATH --python-client DIR

The last class checks `mocapctl stream --osc`: the frames it prints and the bundles it forwards.

Exits 77 (skipped) when python3-liblo cannot be imported.
"""

import argparse
import json
import math
import os
import select
import signal
import struct
import statistics
import subprocess
import sys
import tempfile
import time
import unittest

try:
    import liblo
except ImportError:
    print("skipped: python3-liblo (the liblo module) cannot be imported by", sys.executable)
    sys.exit(77)


def command_line():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--mocapd", required=True)
    parser.add_argument("--mocap", required=True)  # `mocap synth` writes the reloaded clip
    parser.add_argument("--mocapctl", default="")  # empty: no `stream --osc` in this build
    parser.add_argument("--python-client", required=True)
    return parser.parse_args()


ARGS = command_line()
os.environ["MOCAPD"] = ARGS.mocapd
sys.path.insert(0, ARGS.python_client)
import mocap_client  # noqa: E402  (clients/python, stdlib only)
from tests.daemon import Daemon  # noqa: E402  (clients/python/tests/daemon.py)

RATE_HZ = 120.0
SECONDS = 5
DOF_RATE_HZ = 30.0
DOF_BONES = ["root", "lfemur"]


def as_float32(value):
    return struct.unpack("<f", struct.pack("<f", value))[0]


class Receiver:
    """One liblo.Server collecting whole bundles: (timetag, [(address, types, args)])."""

    def __init__(self, protocol=liblo.UDP):
        self.server = liblo.Server(None, protocol)
        self.bundles = []
        self.loose = []  # messages outside a bundle (there must be none)
        self._open = None
        self.server.add_bundle_handlers(self._start, self._end)
        self.server.add_method(None, None, self._message)

    def _start(self, timetag, _user):
        self._open = (timetag, [])

    def _end(self, _user):
        self.bundles.append(self._open)
        self._open = None

    def _message(self, path, args, types, _source):
        (self._open[1] if self._open is not None else self.loose).append((path, types, args))


def receive(receivers, until, timeout_s):
    deadline = time.monotonic() + timeout_s
    while not until() and time.monotonic() < deadline:
        ready, _, _ = select.select([r.server.fileno() for r in receivers], [], [], 0.2)
        for r in receivers:
            # TCP servers keep more sockets than fileno(): poll each one briefly either way.
            if r.server.fileno() in ready or r.server.protocol == liblo.TCP:
                while r.server.recv(0):
                    pass


class OscOutput(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.world = Receiver()
        cls.dofs = Receiver()
        cls.tcp = Receiver(liblo.TCP)
        cls.config_dir = tempfile.TemporaryDirectory(prefix="mocapd-osc-")
        config = os.path.join(cls.config_dir.name, "osc.toml")
        with open(config, "w") as out:
            out.write(f'[[osc]]\ntarget = "127.0.0.1:{cls.world.server.port}"\n'
                      f'clip = "demo"\nrate_hz = {RATE_HZ}\n\n'
                      f'[[osc]]\ntarget = "127.0.0.1:{cls.dofs.server.port}"\n'
                      f'rate_hz = {DOF_RATE_HZ}\nkind = "dof_values"\nmode = "fit"\n'
                      f'bones = {DOF_BONES!r}\nprefix = "show/x"\nstart_time = 1.0\n'
                      f'speed = 0.5\n\n'.replace("'", '"') +
                      f'[[osc]]\ntarget = "127.0.0.1:{cls.tcp.server.port}"\nprotocol = "tcp"\n'
                      f'mode = "loop"\nrate_hz = {DOF_RATE_HZ}\n')
        cls.daemon = Daemon("--config", config)
        cls.client = mocap_client.Client(cls.daemon.address, client_name="osc-test")
        cls.skeleton = cls.client.get_skeleton("demo")
        cls.bone_names = [bone["name"] for bone in cls.skeleton["bones"]]
        wanted = int(RATE_HZ * SECONDS)
        receive([cls.world, cls.dofs, cls.tcp],
                lambda: len(cls.world.bundles) >= wanted, timeout_s=SECONDS * 4)
        cls.received_at = liblo.time()
        cls.stats = cls.client.stats()

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.daemon.stop()
        cls.config_dir.cleanup()

    def query(self, clip_time, kind, mode="raw", bones=()):
        reply = self.client.query("demo", [clip_time], mode=mode, kind=kind, bones=bones)
        return reply["values"]

    def test_world_bundles_addresses_and_type_tags(self):
        bundles = self.world.bundles
        self.assertGreaterEqual(len(bundles), int(RATE_HZ * SECONDS), self.daemon.log())
        self.assertEqual(self.world.loose, [], "every message comes in a bundle")
        expected = [f"/mocap/demo/{name}" for name in self.bone_names] + ["/mocap/demo/time"]
        for index, (_, messages) in enumerate(bundles):
            self.assertEqual([path for path, _, _ in messages], expected, f"bundle {index}")
            self.assertEqual([types for _, types, _ in messages],
                             ["fffffff"] * len(self.bone_names) + ["f"], f"bundle {index}")

    def test_world_timetags_are_wall_clock_and_one_period_apart(self):
        tags = [tag for tag, _ in self.world.bundles]
        # NTP seconds, the receiver's clock: the latest bundle is for a moment just past.
        self.assertLess(abs(self.received_at - tags[-1]), 1.0)
        # One bundle per slot, none lost: every step is exactly one period (a double holds NTP
        # seconds to ~0.5 us).
        steps = [b - a for a, b in zip(tags, tags[1:])]
        for index, step in enumerate(steps):
            self.assertAlmostEqual(step, 1.0 / RATE_HZ, delta=2e-6, msg=f"after bundle {index}")

    def test_world_clip_time_advances_one_period_and_wraps(self):
        duration = self.skeleton_duration()
        times = [messages[-1][2][0] for _, messages in self.world.bundles]
        wrapped = 0
        for a, b in zip(times, times[1:]):
            step = b - a
            if step < 0:
                wrapped += 1
                step += duration
            self.assertAlmostEqual(step, 1.0 / RATE_HZ, delta=2e-5)
        self.assertGreater(wrapped, 0, "5 s of a clip shorter than that wraps (repeat = true)")

    def skeleton_duration(self):
        clip = next(c for c in self.client.list_clips() if c["name"] == "demo")
        return clip["duration_s"]

    def test_world_values_equal_a_query_of_the_same_clip_time(self):
        for _, messages in self.world.bundles[::60]:
            clip_time = messages[-1][2][0]
            values = self.query(clip_time, "world_transforms")
            for bone, (path, _, args) in enumerate(messages[:-1]):
                qx, qy, qz, qw, x, y, z = values[bone * 7:(bone + 1) * 7]
                for got, want in zip(args, [x, y, z, qx, qy, qz, qw]):
                    self.assertAlmostEqual(got, want, delta=1e-4 + 1e-6 * abs(want),
                                           msg=f"{path} at clip time {clip_time}")

    def test_no_bundle_or_message_lost_and_stats_count_them(self):
        bundles = self.world.bundles
        messages = sum(len(m) for _, m in bundles)
        self.assertEqual(messages, len(bundles) * (len(self.bone_names) + 1))
        self.assertEqual(self.stats["osc.outputs"], 3)
        self.assertEqual(self.stats["osc.send_errors"], 0, self.daemon.log())
        self.assertEqual(self.stats["osc.slots_skipped"], 0)
        # Sent by the three outputs up to the STATS request, at least what was received here.
        self.assertGreaterEqual(self.stats["osc.bundles_sent"],
                                len(bundles) + len(self.dofs.bundles) + len(self.tcp.bundles))

    def test_dof_values_of_listed_bones_under_the_prefix(self):
        bundles = self.dofs.bundles
        self.assertGreaterEqual(len(bundles), int(DOF_RATE_HZ * SECONDS) - 2)
        indices = [self.bone_names.index(name) for name in DOF_BONES]
        dof_counts = [len(self.skeleton["bones"][b]["dofs"]) for b in indices]
        expected = [f"/show/x/demo/{name}" for name in DOF_BONES] + ["/show/x/demo/time"]
        duration = self.skeleton_duration()
        first_time = bundles[0][1][-1][2][0]
        self.assertAlmostEqual(first_time, 1.0, delta=1e-6, msg="start_time of the first bundle")
        for tag_index, (_, messages) in enumerate(bundles):
            self.assertEqual([path for path, _, _ in messages], expected)
            self.assertEqual([types for _, types, _ in messages],
                             ["f" * n for n in dof_counts] + ["f"])
            # speed 0.5 at 30 Hz: clip seconds advance 1/60 per bundle, wrapping at the end.
            self.assertAlmostEqual(messages[-1][2][0],
                                   math.fmod(1.0 + tag_index * 0.5 / DOF_RATE_HZ, duration),
                                   delta=1e-5)
        for _, messages in bundles[::20]:
            clip_time = messages[-1][2][0]
            values = self.query(clip_time, "dof_values", mode="fit", bones=indices)
            sent = [v for _, _, args in messages[:-1] for v in args]
            self.assertEqual(len(sent), len(values))
            for got, want in zip(sent, values):
                self.assertAlmostEqual(got, want, delta=1e-3 + 1e-5 * abs(want))

    def test_tcp_output_carries_the_same_bundles(self):
        bundles = self.tcp.bundles
        self.assertGreater(len(bundles), int(DOF_RATE_HZ * SECONDS) // 2, self.daemon.log())
        expected = [f"/mocap/demo/{name}" for name in self.bone_names] + ["/mocap/demo/time"]
        tags = [tag for tag, _ in bundles]
        for a, b in zip(tags, tags[1:]):
            self.assertAlmostEqual(b - a, 1.0 / DOF_RATE_HZ, delta=2e-6)
        for _, messages in bundles:
            self.assertEqual([path for path, _, _ in messages], expected)
        # Mode loop: the root travels on; the values are the loop's at that clip time.
        _, messages = bundles[-1]
        clip_time = messages[-1][2][0]
        values = self.query(clip_time, "world_transforms", mode="loop", bones=[0])
        qx, qy, qz, qw, x, y, z = values
        for got, want in zip(messages[0][2], [x, y, z, qx, qy, qz, qw]):
            self.assertAlmostEqual(got, want, delta=1e-3 + 1e-5 * abs(want))


class OscOutputThroughReloads(unittest.TestCase):
    """[[osc]] takes effect at start only: a reload, failed or not, leaves the output running."""

    def test_output_keeps_running_through_a_failed_and_a_good_reload(self):
        receiver = Receiver()
        with tempfile.TemporaryDirectory(prefix="mocapd-osc-reload-") as folder:
            # A reload needs a [[clip]] (the embedded demo is served only at a start without one).
            subprocess.run([ARGS.mocap, "synth", "--out", folder, "--seconds", "2"], check=True,
                           capture_output=True)
            config = os.path.join(folder, "osc.toml")
            block = (f'[[clip]]\nname = "run"\nskeleton = "synth.asf"\nmotion = "synth_run.amc"\n'
                     f'loop = "off"\n\n'
                     f'[[osc]]\ntarget = "127.0.0.1:{receiver.server.port}"\nrate_hz = 60\n')
            with open(config, "w") as out:
                out.write(block)
            daemon = Daemon("--config", config)
            try:
                client = mocap_client.Client(daemon.address, client_name="osc-reload-test")
                receive([receiver], lambda: len(receiver.bundles) >= 30, timeout_s=10)
                # A malformed block fails the reload (like any config error)...
                with open(config, "w") as out:
                    out.write(block.replace("rate_hz = 60", "rate_hz = 0"))
                daemon.process.send_signal(signal.SIGHUP)
                self.wait_for(client, "reload_failures", 1)
                # ... and a good one with another rate reloads the clips but not the output.
                with open(config, "w") as out:
                    out.write(block.replace("rate_hz = 60", "rate_hz = 10"))
                daemon.process.send_signal(signal.SIGHUP)
                self.wait_for(client, "reloads", 1)
                before = len(receiver.bundles)
                receive([receiver], lambda: len(receiver.bundles) >= before + 60, timeout_s=10)
                client.close()
            finally:
                daemon.stop()
        tags = [tag for tag, _ in receiver.bundles]
        self.assertGreaterEqual(len(tags), 90)
        for a, b in zip(tags, tags[1:]):
            self.assertAlmostEqual(b - a, 1.0 / 60, delta=2e-6, msg="still 60 Hz, nothing lost")

    def wait_for(self, client, key, value):
        deadline = time.monotonic() + 20
        while client.stats()[key] < value:
            self.assertLess(time.monotonic(), deadline, f"STATS {key} never reached {value}")
            time.sleep(0.05)


@unittest.skipUnless(ARGS.mocapctl, "no mocapctl with OSC in this build")
class MocapctlStreamOsc(unittest.TestCase):
    """`mocapctl stream --osc`: one bundle per frame it receives, the values it prints."""

    def test_every_printed_frame_is_forwarded_as_one_bundle(self):
        receiver = Receiver()
        daemon = Daemon()
        # Files, not pipes: nobody reads a pipe while the bundles are received.
        out_file = tempfile.TemporaryFile("w+")
        err_file = tempfile.TemporaryFile("w+")
        try:
            bones = [b["name"] for b in mocap_client.Client(daemon.address).get_skeleton(
                "demo")["bones"]]
            ctl = subprocess.Popen(
                [ARGS.mocapctl, "--server", daemon.address, "stream", "demo", "--rate", "50",
                 "--seconds", "2", "--kind", "world_transforms", "--format", "json",
                 "--osc", f"127.0.0.1:{receiver.server.port}", "--osc-prefix", "ctl"],
                stdout=out_file, stderr=err_file, text=True)
            receive([receiver], lambda: ctl.poll() is not None, timeout_s=30)
            ctl.wait(timeout=30)
            receive([receiver], lambda: False, timeout_s=0.5)  # the last datagrams
            out_file.seek(0)
            err_file.seek(0)
            out, err = out_file.read(), err_file.read()
        finally:
            out_file.close()
            err_file.close()
            daemon.stop()
        self.assertEqual(ctl.returncode, 0, err)
        frames = [json.loads(line) for line in out.splitlines()]
        self.assertGreaterEqual(len(frames), 90)
        self.assertIn(f"osc: {len(frames)} bundle(s) sent to 127.0.0.1:{receiver.server.port}, "
                      "0 send error(s)", err)
        self.assertEqual(len(receiver.bundles), len(frames), "one bundle per frame, none lost")
        expected = [f"/ctl/demo/{name}" for name in bones] + ["/ctl/demo/time"]
        tags = [tag for tag, _ in receiver.bundles]
        # The frames' server times (when each was sampled: on the rate's grid, late by the
        # stream thread's wake-up; the first goes at once) mapped onto this machine's wall clock.
        # One wake-up on a busy 2-core machine can be late by more than a period, so each step
        # only has to move forward by less than a period plus 0.1 s; the typical step (the
        # median, which a few late wake-ups do not move) is 1/50 s.
        steps = [b - a for a, b in zip(tags[1:], tags[2:])]
        for step in steps:
            self.assertGreater(step, 0.0)
            self.assertLess(step, 1.0 / 50 + 0.1)
        self.assertAlmostEqual(statistics.median(steps), 1.0 / 50, delta=1e-3)
        self.assertLess(abs(liblo.time() - tags[-1]), 5.0)
        for frame, (_, messages) in zip(frames, receiver.bundles):
            self.assertEqual([path for path, _, _ in messages], expected)
            self.assertEqual([types for _, types, _ in messages], ["fffffff"] * len(bones) + ["f"])
            self.assertAlmostEqual(messages[-1][2][0], frame["clip_time"], delta=1e-5)
            for name, (_, _, args) in zip(bones, messages):
                v = frame["bones"][name]
                for got, want in zip(args, [v[k] for k in ("x", "y", "z", "qx", "qy", "qz", "qw")]):
                    self.assertAlmostEqual(got, want, delta=1e-5 + 1e-6 * abs(want))


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
