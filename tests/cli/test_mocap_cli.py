#!/usr/bin/env python3
"""Contract tests of the `mocap` command-line tool.

Run: test_mocap_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The shared_data group compares `mocap fk` with every reference/*.fk.json and checks errors on
the broken files; it exits 77 (CTest: skipped) when the shared data directory is absent.
"""

import glob
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

from cli_support import DATA, MOCAP, CliTestCase, have_data, main, mocap_file, run

CMU_BONES = ("lhipjoint lfemur ltibia lfoot ltoes rhipjoint rfemur rtibia rfoot rtoes lowerback "
             "upperback thorax lowerneck upperneck head lclavicle lhumerus lradius lwrist lhand "
             "lfingers lthumb rclavicle rhumerus rradius rwrist rhand rfingers rthumb").split()
SUBCOMMANDS = ["inspect", "fk", "sample", "synth", "play", "fit", "loop", "plot", "retarget",
               "export", "urdf"]
UNITS_PER_METRE = 0.45 / 0.0254


def max_pose_difference(a, b):
    """Largest coordinate difference between two {"root", "tips"} poses with equal keys."""
    worst = max(abs(x - y) for x, y in zip(a["root"], b["root"]))
    for bone, tip in b["tips"].items():
        worst = max(worst, max(abs(x - y) for x, y in zip(a["tips"][bone], tip)))
    return worst


class SyntheticData(CliTestCase):
    """Everything that needs no shared data: synth round trips, help, exit codes, play."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = cls.tmp.name
        for kind in ("run", "walk"):
            result = run("synth", "--out", cls.dir, "--kind", kind, "--seconds", "2.2")
            assert result.returncode == 0, result.stderr
        cls.asf = os.path.join(cls.dir, "synth.asf")
        cls.walk = os.path.join(cls.dir, "synth_walk.amc")
        cls.run_amc = os.path.join(cls.dir, "synth_run.amc")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def fk(self, amc, *extra):
        result = run("fk", self.asf, amc, "--json", *extra)
        self.assert_ok(result)
        self.assert_python_json_format(result.stdout)
        return json.loads(result.stdout)

    def test_help_on_every_subcommand(self):
        top = run("--help")
        self.assert_ok(top)
        for name in SUBCOMMANDS:
            self.assertIn(name, top.stdout)
            result = run(name, "--help")
            self.assert_ok(result)
            self.assertIn("Usage", result.stdout)
            self.assertIn(name, result.stdout)

    def test_no_subcommand_is_bad_input(self):
        self.assert_bad_input(run())

    def test_synth_writes_both_files(self):
        self.assertTrue(os.path.getsize(self.asf) > 1000)
        with open(self.walk) as f:
            lines = f.read().splitlines()
        self.assertTrue(lines[0].startswith("#"))
        self.assertIn(":DEGREES", lines[:4])
        self.assertIn("1", lines)  # first frame label

    def test_synth_inspect_round_trip(self):
        result = run("inspect", self.asf, self.walk, "--json")
        self.assert_ok(result)
        self.assert_python_json_format(result.stdout)
        info = json.loads(result.stdout)
        bones = info["skeleton"]["bones"]
        self.assertEqual([b["name"] for b in bones], ["root"] + CMU_BONES)
        self.assertIsNone(bones[0]["parent"])
        parents = {b["name"]: b["parent"] for b in bones}
        self.assertEqual(parents["lfemur"], "lhipjoint")
        self.assertEqual(parents["lclavicle"], "thorax")
        self.assertEqual(parents["rthumb"], "rwrist")
        self.assertEqual(info["skeleton"]["units"], {"mass": 1.0, "length": 0.45, "angle": "deg"})
        self.assertEqual(info["skeleton"]["hierarchy"]["root"], ["lhipjoint", "rhipjoint",
                                                                 "lowerback"])
        self.assertEqual(info["motion"]["frames"], 264)
        self.assertEqual(info["motion"]["first_frame_label"], 1)
        self.assertAlmostEqual(info["motion"]["duration"], 263 / 120, places=12)
        text = run("inspect", self.asf)
        self.assert_ok(text)
        self.assertIn("lthumb", text.stdout)

    def test_synth_options(self):
        with tempfile.TemporaryDirectory() as out:
            result = run("synth", "--out", os.path.join(out, "new", "dir"), "--kind", "walk",
                         "--seconds", "1", "--fps", "60")
            self.assert_ok(result)
            info = json.loads(run("inspect", os.path.join(out, "new", "dir", "synth.asf"),
                                  os.path.join(out, "new", "dir", "synth_walk.amc"), "--json",
                                  "--fps", "60").stdout)
            self.assertEqual(info["motion"]["frames"], 60)

    def test_fk_all_frames_and_selected_frames(self):
        every = self.fk(self.walk)
        self.assertEqual(every["bones"], CMU_BONES)
        self.assertEqual([f["frame"] for f in every["frames"]], list(range(264)))
        some = self.fk(self.walk, "--frames", "0,10,263")
        self.assertEqual([f["frame"] for f in some["frames"]], [0, 10, 263])
        self.assertEqual(some["frames"][1], every["frames"][10])
        # Tips breadth first from the root.
        tips = list(some["frames"][0]["tips"])
        self.assertEqual(tips[:6], ["lhipjoint", "rhipjoint", "lowerback", "lfemur", "rfemur",
                                    "upperback"])
        self.assertEqual(sorted(tips), sorted(CMU_BONES))

    def test_walk_is_a_plausible_gait(self):
        frames = self.fk(self.walk)["frames"]

        def contact(frame, side):
            tips = frame["tips"]
            return min(tips[side + "tibia"][1] - 0.5, tips[side + "foot"][1],
                       tips[side + "toes"][1])

        lowest = [min(contact(f, "l"), contact(f, "r")) for f in frames]
        # One foot is always (roughly) on the ground at y = 0.
        self.assertLess(max(abs(y) for y in lowest), 0.5)
        speed = (frames[-1]["root"][2] - frames[0]["root"][2]) / (263 / 120) / UNITS_PER_METRE
        self.assertGreater(speed, 0.8)
        self.assertLess(speed, 1.8)
        heights = [f["root"][1] / UNITS_PER_METRE for f in frames]
        self.assertGreater(min(heights), 0.85)
        self.assertLess(max(heights) - min(heights), 0.10)  # a slight bob, not a hop
        head = frames[0]["tips"]["head"][1] / UNITS_PER_METRE
        self.assertGreater(head, 1.45)
        self.assertLess(head, 1.90)

    def test_run_has_flight_and_is_faster(self):
        frames = self.fk(self.run_amc)["frames"]

        def contact(frame, side):
            tips = frame["tips"]
            return min(tips[side + "tibia"][1] - 0.5, tips[side + "foot"][1],
                       tips[side + "toes"][1])

        lowest = [min(contact(f, "l"), contact(f, "r")) for f in frames]
        airborne = sum(1 for y in lowest if y > 0.1)
        self.assertGreater(airborne / len(frames), 0.15)
        self.assertLess(airborne / len(frames), 0.6)
        self.assertGreater(min(lowest), -0.5)
        speed = (frames[-1]["root"][2] - frames[0]["root"][2]) / (263 / 120) / UNITS_PER_METRE
        self.assertGreater(speed, 2.0)
        self.assertLess(speed, 5.0)

    def test_sample_at_frame_times_equals_fk(self):
        frames = [0, 1, 57, 120, 263]
        fk = self.fk(self.walk, "--frames", ",".join(map(str, frames)))
        times = ",".join(repr(f / 120) for f in frames)
        result = run("sample", self.asf, self.walk, "--mode", "raw", "--times", times, "--json")
        self.assert_ok(result)
        self.assert_python_json_format(result.stdout)
        sampled = json.loads(result.stdout)
        self.assertEqual(sampled["bones"], fk["bones"])
        self.assertEqual([s["time"] for s in sampled["samples"]], [f / 120 for f in frames])
        for sample, frame in zip(sampled["samples"], fk["frames"]):
            self.assertEqual(list(sample["tips"]), list(frame["tips"]))
            self.assertLess(max_pose_difference(sample, frame), 1e-9)

    def test_sample_between_frames_lies_between(self):
        result = run("sample", self.asf, self.walk, "--times", "0.5,0.504166666", "--json")
        self.assert_ok(result)
        a, b = json.loads(result.stdout)["samples"]
        fk = self.fk(self.walk, "--frames", "60,61")["frames"]
        for axis in range(3):
            lo = min(fk[0]["root"][axis], fk[1]["root"][axis]) - 1e-9
            hi = max(fk[0]["root"][axis], fk[1]["root"][axis]) + 1e-9
            self.assertTrue(lo <= b["root"][axis] <= hi)
        self.assertLess(max_pose_difference(a, fk[0]), 1e-9)

    def test_sample_number_format_matches_python(self):
        # Python's repr switches to exponent notation below 1e-4; -0.0 keeps its sign.
        times = [1e-05, 0.0001, 1.5e-07, 0.1, 2.0, 0.0]
        result = run("sample", self.asf, self.walk, "--times", "1e-05,0.0001,1.5e-7,.1,2,-0",
                     "--json")
        self.assert_ok(result)
        self.assert_python_json_format(result.stdout)
        self.assertIn('"time": 1e-05,', result.stdout)
        self.assertIn('"time": 2.0,', result.stdout)
        self.assertIn('"time": -0.0,', result.stdout)
        self.assertEqual([s["time"] for s in json.loads(result.stdout)["samples"]], times)

    def test_sample_modes(self):
        # fit and loop work (test_mocap_fit_cli.py); without their settings they are bad input.
        self.assert_bad_input(run("sample", self.asf, self.walk, "--mode", "fit", "--times", "0"),
                              "--tolerance")
        self.assert_bad_input(run("sample", self.asf, self.walk, "--mode", "loop", "--times",
                                  "0"), "--loop")
        self.assert_bad_input(run("sample", self.asf, self.walk, "--mode", "bogus", "--times",
                                  "0"), "bogus")

    def test_bad_flags_and_values(self):
        cases = [
            (["fk", self.asf], None),
            (["fk", self.asf, self.walk, "--frames", "abc"], "--frames"),
            (["fk", self.asf, self.walk, "--frames", "0,,2"], "--frames"),
            (["fk", self.asf, self.walk, "--frames", "-1"], None),
            (["fk", self.asf, self.walk, "--frames", "264"], "264"),
            (["fk", self.asf, self.walk, "--no-such-flag"], "--no-such-flag"),
            (["fk", self.asf, os.path.join(self.dir, "missing.amc")], "missing.amc"),
            (["inspect", os.path.join(self.dir, "missing.asf")], "missing.asf"),
            (["inspect", self.asf, "--fps", "0"], "--fps"),
            (["sample", self.asf, self.walk], "--times"),
            (["sample", self.asf, self.walk, "--times", "0,nan"], "--times"),
            (["sample", self.asf, self.walk, "--times", "99"], "outside"),
            (["sample", self.asf, self.walk, "--times", "0", "--fps", "-5"], "--fps"),
            (["synth"], "--out"),
            (["synth", "--out", self.dir, "--kind", "jog"], "--kind"),
            (["synth", "--out", self.dir, "--seconds", "0"], "--seconds"),
            (["synth", "--out", self.asf], self.asf),
            (["play", self.asf], "both"),
            (["play", "--rate", "0"], "--rate"),
            (["play", "--speed", "-1"], "--speed"),
            (["play", "--seconds", "-2"], "--seconds"),
            (["bogus-command"], None),
        ]
        for args, fragment in cases:
            with self.subTest(args=args):
                self.assert_bad_input(run(*args), *([fragment] if fragment else []))

    def test_fk_rejects_motion_of_another_skeleton(self):
        with tempfile.TemporaryDirectory() as out:
            broken = os.path.join(out, "broken.amc")
            with open(self.walk) as f:
                text = f.read()
            with open(broken, "w") as f:
                f.write(text.replace("lfemur", "lfemurx", 1))
            self.assert_bad_input(run("fk", self.asf, broken), "broken.amc")

    def test_play_demo_for_a_while(self):
        started = time.monotonic()
        result = run("play", "--seconds", "1.0", "--rate", "20", timeout=30)
        elapsed = time.monotonic() - started
        self.assert_ok(result)
        lines = result.stdout.splitlines()
        self.assertGreaterEqual(len(lines), 10)  # 21 ticks at 0, 0.05, ..., 1.0 s; slack for load
        self.assertLessEqual(len(lines), 22)
        self.assertGreater(elapsed, 0.9)  # real time, not as fast as possible
        clip_times = [float(line.split("clip")[1].split()[0]) for line in lines]
        self.assertEqual(clip_times, sorted(clip_times))
        self.assertIn("frame", lines[0])
        self.assertIn("foot height", lines[0])

    def test_play_files_with_speed(self):
        result = run("play", self.asf, self.walk, "--seconds", "0.5", "--rate", "10", "--speed",
                     "2", timeout=30)
        self.assert_ok(result)
        last = result.stdout.splitlines()[-1]
        clip_time = float(last.split("clip")[1].split()[0])
        self.assertGreater(clip_time, 0.7)  # twice as fast as the wall clock

    def test_play_stops_cleanly_on_sigint(self):
        process = subprocess.Popen([MOCAP, "play", "--rate", "50"], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True)
        time.sleep(1.0)
        process.send_signal(signal.SIGINT)
        try:
            stdout, stderr = process.communicate(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            self.fail("mocap play did not stop on SIGINT")
        self.assertEqual(process.returncode, 0, stderr)
        self.assertIn("interrupted", stderr)
        self.assertGreater(len(stdout.splitlines()), 3)


class SharedData(CliTestCase):
    """Real CMU/HDM05 files and the FK reference files in ../shared/data."""

    def setUp(self):
        if not have_data():
            self.skipTest(f"shared test data not found at {DATA}; skipping")

    def reference_pairs(self):
        references = sorted(glob.glob(os.path.join(DATA, "reference", "*.fk.json")))
        self.assertGreater(len(references), 0)
        for reference in references:
            clip = os.path.basename(reference)[: -len(".fk.json")]
            amcs = glob.glob(os.path.join(DATA, "mocap", "*", clip + ".amc"))
            self.assertEqual(len(amcs), 1, f"AMC of {clip}")
            asfs = glob.glob(os.path.join(os.path.dirname(amcs[0]), "*.asf"))
            self.assertEqual(len(asfs), 1, f"ASF beside {amcs[0]}")
            yield reference, asfs[0], amcs[0]

    def test_fk_matches_every_reference(self):
        for reference, asf, amc in self.reference_pairs():
            with self.subTest(reference=os.path.basename(reference)):
                with open(reference) as f:
                    expected = json.load(f)
                frames = ",".join(str(frame["frame"]) for frame in expected["frames"])
                result = run("fk", asf, amc, "--frames", frames, "--json")
                self.assert_ok(result)
                self.assert_python_json_format(result.stdout)
                actual = json.loads(result.stdout)
                self.assertEqual(list(actual), ["bones", "frames"])
                self.assertEqual(actual["bones"], expected["bones"])
                self.assertEqual(len(actual["frames"]), len(expected["frames"]))
                for got, want in zip(actual["frames"], expected["frames"]):
                    self.assertEqual(list(got), ["frame", "root", "tips"])
                    self.assertEqual(got["frame"], want["frame"])
                    self.assertEqual(list(got["tips"]), list(want["tips"]))
                    self.assertLess(max_pose_difference(got, want), 1e-9)

    def test_fk_every_frame_by_default(self):
        result = run("fk", mocap_file("cmu_02/02.asf"), mocap_file("cmu_02/02_01.amc"), "--json")
        self.assert_ok(result)
        frames = json.loads(result.stdout)["frames"]
        self.assertEqual([f["frame"] for f in frames], list(range(343)))

    def test_fk_frame_out_of_range(self):
        self.assert_bad_input(run("fk", mocap_file("cmu_09/09-run.asf"),
                                  mocap_file("cmu_09/09_06-run.amc"), "--frames", "0,141"),
                              "141", "out of range")

    def test_truncated_amc_is_bad_input(self):
        for command in ("fk", "inspect"):
            with self.subTest(command=command):
                self.assert_bad_input(
                    run(command, mocap_file("encadyma_motion-out/golf.asf"),
                        mocap_file("encadyma_motion-out/golf_01.amc")), "golf_01.amc")

    def test_debug_asf_is_bad_input(self):
        asf = mocap_file("encadyma_motion-out/debug.asf")
        for args in (["inspect", asf], ["fk", asf, mocap_file("encadyma_motion-out/null.amc")],
                     ["play", asf, mocap_file("encadyma_motion-out/null.amc"), "--seconds",
                      "0.1"]):
            with self.subTest(args=args[0]):
                self.assert_bad_input(run(*args), "debug.asf")

    def test_sample_at_frame_times_equals_fk(self):
        asf, amc = mocap_file("cmu_09/09-run.asf"), mocap_file("cmu_09/09_06-run.amc")
        frames = [0, 33, 70, 140]
        fk = json.loads(run("fk", asf, amc, "--frames", ",".join(map(str, frames)),
                            "--json").stdout)
        result = run("sample", asf, amc, "--mode", "raw", "--times",
                     ",".join(repr(f / 120) for f in frames), "--json")
        self.assert_ok(result)
        for sample, frame in zip(json.loads(result.stdout)["samples"], fk["frames"]):
            self.assertLess(max_pose_difference(sample, frame), 1e-9)

    def test_inspect_real_clip(self):
        result = run("inspect", mocap_file("cmu_02/02.asf"), mocap_file("cmu_02/02_01.amc"),
                     "--json")
        self.assert_ok(result)
        info = json.loads(result.stdout)
        self.assertEqual([b["name"] for b in info["skeleton"]["bones"]], ["root"] + CMU_BONES)
        lfemur = info["skeleton"]["bones"][2]
        self.assertEqual(lfemur["dofs"], ["rx", "ry", "rz"])
        self.assertEqual(lfemur["length"], 7.59371)
        self.assertEqual(info["motion"]["frames"], 343)
        self.assertAlmostEqual(info["motion"]["duration"], 342 / 120, places=12)

    def test_play_real_clip(self):
        result = run("play", mocap_file("cmu_09/09-run.asf"), mocap_file("cmu_09/09_06-run.amc"),
                     "--seconds", "0.3", "--rate", "10", timeout=30)
        self.assert_ok(result)
        self.assertGreaterEqual(len(result.stdout.splitlines()), 2)


if __name__ == "__main__":
    sys.exit(main(SyntheticData, SharedData))
