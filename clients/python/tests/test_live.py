"""The Python client against a real mocapd (set MOCAPD=path, or run_tests.py --mocapd PATH)."""

import math
import os
import pathlib
import tempfile
import time
import unittest

import mocap_client
from mocap_client import ServerError, wire

from .daemon import Daemon, daemon_path


@unittest.skipUnless(daemon_path(), "MOCAPD is not set: no mocapd binary to test against")
class LiveServer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.daemon = Daemon()

    @classmethod
    def tearDownClass(cls):
        cls.daemon.stop()

    def setUp(self):
        self.client = mocap_client.Client(self.daemon.address, client_name="mocap-py-test")

    def tearDown(self):
        self.client.close()

    def demo_clip(self):
        clips = self.client.list_clips()
        self.assertTrue(clips, "the daemon serves no clips")
        names = [clip["name"] for clip in clips]
        self.assertIn("demo", names)
        return clips[names.index("demo")]

    def test_handshake(self):
        self.assertEqual(self.client.version, wire.PROTOCOL_VERSION)
        self.assertTrue(self.client.welcome["server_name"].startswith("mocapd"))
        for capability in ("query", "subscribe", "time", "stats", "catch-up"):
            self.assertTrue(self.client.has_capability(capability), capability)

    def test_unoffered_version_is_refused(self):
        with self.assertRaises(ServerError) as caught:
            mocap_client.Client(self.daemon.address, versions=(999,))
        self.assertEqual(caught.exception.code_name, "unsupported_version")

    def test_list_and_skeleton(self):
        clip = self.demo_clip()
        self.assertGreater(clip["duration_s"], 0)
        self.assertGreater(clip["frame_count"], 1)
        skeleton = self.client.get_skeleton("demo")
        self.assertEqual(skeleton["clip"], "demo")
        self.assertEqual(skeleton["bones"][0]["name"], "root")
        self.assertEqual(len(skeleton["bones"]), 31)  # root + the synthetic skeleton's 30 bones

    def test_loop_window_by_version(self):
        clip = self.demo_clip()
        self.assertTrue(clip["has_loop"])
        first, last = clip["loop_first_frame"], clip["loop_last_frame"]
        self.assertLess(first, last)
        self.assertLess(last, clip["frame_count"])
        # The demo run closes through a recorded window: its frames are one cycle.
        self.assertEqual(clip["loop_transition_s"], 0.0)
        self.assertAlmostEqual((last - first) / clip["fps"], clip["loop_period_s"], places=9)
        # A version 1 session gets the same clips without the window.
        with mocap_client.Client(self.daemon.address, versions=(1,)) as old:
            self.assertEqual(old.version, 1)
            old_clip = next(c for c in old.list_clips() if c["name"] == "demo")
        self.assertNotIn("loop_first_frame", old_clip)
        self.assertEqual(old_clip, {key: value for key, value in clip.items()
                                    if key not in ("loop_first_frame", "loop_last_frame",
                                                   "loop_transition_s")})

    def test_query(self):
        skeleton = self.client.get_skeleton("demo")
        poses = self.client.query("demo", [0.0, 0.25, 0.5], mode="raw", kind="world_tips")
        bone_count = len(skeleton["bones"])
        self.assertEqual(poses["layout"]["bones"], list(range(bone_count)))
        self.assertEqual(poses["clip_times"], [0.0, 0.25, 0.5])
        self.assertEqual(len(poses["values"]), 3 * 3 * bone_count)
        self.assertTrue(all(math.isfinite(v) for v in poses["values"]))
        # The root travels along +Z (synth.hpp): its z grows over half a second.
        self.assertGreater(poses["values"][2 * 3 * bone_count + 2], poses["values"][2])
        subset = self.client.query("demo", [0.1], mode="raw", kind="local_quaternions",
                                   bones=[3, 1])
        self.assertEqual(subset["layout"]["bones"], [3, 1])
        quaternion = subset["values"][:4]
        self.assertAlmostEqual(sum(q * q for q in quaternion), 1.0, places=9)

    def test_fit_mode_is_served_or_refused_as_unsupported(self):
        # A server without a fitter (only raw clips) must say so with `unsupported`.
        try:
            poses = self.client.query("demo", [0.5], mode="fit", kind="world_tips", bones=[0])
        except ServerError as error:
            self.assertEqual(error.code_name, "unsupported", error.text)
        else:
            self.assertEqual(poses["clip_times"], [0.5])

    def test_pipelined_requests_match_by_id(self):
        ids = [self.client.send("QUERY", {"clip": "demo", "mode": "raw", "kind": "world_tips",
                                          "bones": [0], "times": [t / 10]}) for t in range(8)]
        stats_id = self.client.send("STATS")
        for t, request_id in reversed(list(enumerate(ids))):
            reply = self.client.wait(request_id)
            self.assertEqual(reply.type, "POSES")
            self.assertEqual(reply.fields["clip_times"], [t / 10])
        self.assertEqual(self.client.wait(stats_id).type, "STATS_REPLY")

    def test_errors_carry_code_and_request_id(self):
        request_id = self.client.send("QUERY", {"clip": "no-such-clip", "mode": "raw",
                                                "kind": "world_tips", "times": [0.0]})
        with self.assertRaises(ServerError) as caught:
            self.client.wait(request_id)
        self.assertEqual(caught.exception.code, wire.ERROR_CODES["unknown_clip"])
        self.assertEqual(caught.exception.request_id, request_id)
        self.assertIn("no-such-clip", caught.exception.text)
        with self.assertRaises(ServerError) as caught:
            self.client.query("demo", [0.0], mode="raw", bones=[999])
        self.assertEqual(caught.exception.code_name, "invalid_argument")
        # The session goes on after an error.
        self.assertTrue(self.client.list_clips())

    def test_subscribe_a_few_frames(self):
        subscription = self.client.subscribe("demo", rate_hz=200.0, mode="raw", repeat=True,
                                             kind="world_tips", bones=[0])
        self.assertGreater(subscription.rate_hz, 0)
        frames = []
        for pose in subscription:
            frames.append(pose)
            if len(frames) == 10:
                break
        sequences = [pose["sequence"] for pose in frames]
        stamps = [pose["server_time_ns"] for pose in frames]
        self.assertEqual(sequences, sorted(set(sequences)))
        self.assertEqual(stamps, sorted(stamps))
        self.assertTrue(all(pose["subscription_id"] == subscription.subscription_id
                            for pose in frames))
        self.assertEqual(len(frames[0]["values"]), 3)
        ended = subscription.unsubscribe()
        self.assertEqual(ended["subscription_id"], subscription.subscription_id)
        self.assertGreaterEqual(ended["frames_sent"], 10)
        self.assertEqual(list(subscription), [])

    def test_catch_up_stream_keeps_its_schedule(self):
        subscription = self.client.subscribe("demo", rate_hz=500.0, mode="raw", repeat=True,
                                             kind="world_tips", bones=[0], catch_up=True)
        frames = []
        for pose in subscription:
            frames.append(pose)
            if len(frames) == 20:
                break
        sequences = [pose["sequence"] for pose in frames]
        self.assertEqual(sequences, sorted(set(sequences)))
        stamps = [pose["server_time_ns"] for pose in frames]
        self.assertEqual(stamps, sorted(stamps))
        subscription.unsubscribe()

    def test_time_sync(self):
        sync = self.client.sync_clock(8)
        self.assertEqual(sync.sample_count, 8)
        self.assertGreaterEqual(sync.delay_ns, 0)
        self.assertLess(sync.delay_ns, 50_000_000)
        # Same host, same monotonic clock: the offset is about zero (well inside the delay).
        self.assertLess(abs(sync.offset_ns), max(sync.delay_ns, 1_000_000))
        server_now = sync.local_to_server(time.monotonic_ns())
        self.assertLess(abs(self.client.server_to_local(server_now) - time.monotonic_ns()),
                        1_000_000_000)

    def test_unix_socket_and_ipv6(self):
        with tempfile.TemporaryDirectory(prefix="mocap-py-unix-") as directory:
            unix = f"unix:{directory}/mocapd.sock"
            daemon = Daemon("--listen", unix, "--listen", "[::1]:0")
            try:
                self.assertEqual(daemon.endpoints[1], unix)
                with mocap_client.Client(unix) as over_unix:
                    self.assertTrue(over_unix.list_clips())
                self.assertTrue(daemon.endpoints[2].startswith("[::1]:"))
                with mocap_client.Client(daemon.endpoints[2]) as over_v6:
                    self.assertEqual(len(over_v6.get_skeleton("demo")["bones"]), 31)
            finally:
                daemon.stop()

    def test_stats(self):
        stats = self.client.stats()
        self.assertTrue(stats)
        self.assertTrue(all(isinstance(v, (int, str)) for v in stats.values()))


# The simulated rig the tests share; MOCAP_SIM_RIG overrides the path (CTest sets it).
_RIG = os.environ.get("MOCAP_SIM_RIG") or str(
    pathlib.Path(__file__).resolve().parents[3] / "tests" / "fixtures" / "sim_rig.toml")


@unittest.skipUnless(daemon_path(), "MOCAPD is not set: no mocapd binary to test against")
class LiveRig(unittest.TestCase):
    def test_rig_playback_and_control(self):
        self.assertTrue(os.path.isfile(_RIG), f"rig fixture {_RIG} is missing")
        daemon = Daemon("--rig", _RIG)
        try:
            with mocap_client.Client(daemon.address) as c:
                self.assertTrue(c.has_capability("rig-playback"))
                self.assertEqual(c.rig_playback("demo", mode="fit", speed=0.5, loop=False),
                                 "disarmed")
                stats = c.stats()
                self.assertEqual((stats["rig.mode"], stats["rig.speed"], stats["rig.loop"]),
                                 ("fit", "0.5", 0))
                with self.assertRaises(ServerError) as caught:
                    c.rig_playback("jog")
                self.assertEqual(caught.exception.code, wire.ERROR_CODES["unknown_clip"])
                self.assertIn("RIG_PLAYBACK.clip", str(caught.exception))
                self.assertEqual(c.rig_control("arm"), "armed")
                self.assertEqual(c.rig_control("estop"), "estopped")
        finally:
            daemon.stop()


if __name__ == "__main__":
    unittest.main()
