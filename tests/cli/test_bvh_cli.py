#!/usr/bin/env python3
"""Every `mocap` subcommand that reads a clip takes a BVH file in place of SKEL MOTION.

Run: test_bvh_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The synthetic group writes small BVH files of its own; the shared_data group reads
bvh/cmu_131_01.bvh and exits 77 (CTest: skipped) when the shared data directory is absent.
"""

import json
import math
import os
import sys
import tempfile

from cli_support import DATA, CliTestCase, main, run

# Root at (1, 2, 3) at rest, a leg of 10 and a foot of 5 straight down. Frame 1 moves the root
# to (10, 20, 30) and turns it 90 degrees about z; frame 2 turns the leg instead. 4 fps.
LEG_BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -5 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.25
1 2 3 0 0 0 0 0 0
10 20 30 90 0 0 0 0 0
10 20 30 0 0 0 90 0 0
"""
# The Leg's End Site per frame, by hand: Rz(90) takes (x, y, z) to (-y, x, z).
LEG_FOOT = [[1, -13, 3], [25, 20, 30], [15, 10, 30]]
LEG_ROOT = [[1, 2, 3], [10, 20, 30], [10, 20, 30]]


def swing_bvh(seconds=2.0, fps=30):
    """A root that walks along x at 1 unit/s while the leg swings with a period of 1 s."""
    frames = int(seconds * fps) + 1
    lines = []
    for f in range(frames):
        t = f / fps
        lines.append(f"{t:.6f} 10 0 0 0 0 {30 * math.sin(2 * math.pi * t):.9f} 0 0")
    return (LEG_BVH.split("MOTION")[0] + "MOTION\n" + f"Frames: {frames}\n" +
            f"Frame Time: {1 / fps:.12f}\n" + "\n".join(lines) + "\n")


class SyntheticBvh(CliTestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.leg = os.path.join(cls.tmp.name, "leg.bvh")
        with open(cls.leg, "w") as out:
            out.write(LEG_BVH)
        cls.swing = os.path.join(cls.tmp.name, "swing.bvh")
        with open(cls.swing, "w") as out:
            out.write(swing_bvh())

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_inspect_reports_the_file_rate_and_bones(self):
        result = run("inspect", self.leg, "--json")
        self.assert_ok(result)
        report = json.loads(result.stdout)
        self.assertEqual(report["motion"]["fps"], 4.0)
        self.assertEqual(report["motion"]["frames"], 3)
        names = [bone["name"] for bone in report["skeleton"]["bones"]]
        self.assertEqual(names[0], "Hips")
        self.assertIn("Leg", names)

    def test_fk_gives_the_hand_computed_joints(self):
        result = run("fk", self.leg, "--json")
        self.assert_ok(result)
        frames = json.loads(result.stdout)["frames"]
        self.assertEqual(len(frames), 3)
        for f, frame in enumerate(frames):
            for axis in range(3):
                self.assertAlmostEqual(frame["root"][axis], LEG_ROOT[f][axis], places=12)
                self.assertAlmostEqual(frame["tips"]["Leg"][axis], LEG_FOOT[f][axis], places=12)

    def test_sample_between_frames_uses_the_file_rate(self):
        # t = 0.125 s is halfway between frames 0 and 1 at 4 fps (not at the AMC default 120).
        result = run("sample", self.leg, "--times", "0.125", "--json")
        self.assert_ok(result)
        root = json.loads(result.stdout)["samples"][0]["root"]
        for axis in range(3):
            self.assertAlmostEqual(root[axis], (LEG_ROOT[0][axis] + LEG_ROOT[1][axis]) / 2,
                                   places=12)

    def test_fit_loop_and_play_take_a_bvh(self):
        fit = run("fit", self.swing, "--tolerance", "0.01", "--json")
        self.assert_ok(fit)
        self.assertLessEqual(json.loads(fit.stdout)["max_error"], 0.01)
        loop = run("loop", self.swing, "--loop", "0:30", "--json", "--quiet")
        self.assert_ok(loop)
        # One cycle is 1 s of walking at 1 unit/s along x.
        self.assertAlmostEqual(json.loads(loop.stdout)["stride"][0], 1.0, places=6)
        play = run("play", self.swing, "--seconds", "0.2")
        self.assert_ok(play)

    def test_retarget_finds_the_legs_of_a_bvh_by_their_shape(self):
        # The synthetic walk written as BVH, its bones renamed so that no CMU leg name is left:
        # --leg-scale must find the legs from the skeleton's shape.
        synth = run("synth", "--out", self.tmp.name, "--kind", "walk", "--seconds", "3")
        self.assert_ok(synth)
        bvh = os.path.join(self.tmp.name, "walk.bvh")
        exported = run("export", os.path.join(self.tmp.name, "synth.asf"),
                       os.path.join(self.tmp.name, "synth_walk.amc"), "--format", "bvh",
                       "--out", bvh)
        self.assert_ok(exported)
        with open(bvh) as f:
            text = f.read()
        for cmu, other in (("lfemur", "LeftUpLeg"), ("ltibia", "LeftLeg"), ("lfoot", "LeftFoot"),
                           ("ltoes", "LeftToe"), ("rfemur", "RightUpLeg"), ("rtibia", "RightLeg"),
                           ("rfoot", "RightFoot"), ("rtoes", "RightToe")):
            text = text.replace(f"JOINT {cmu}\n", f"JOINT {other}\n")
        renamed = os.path.join(self.tmp.name, "renamed.bvh")
        with open(renamed, "w") as f:
            f.write(text)
        result = run("retarget", renamed, "--leg-scale", "0.6", "--json", "--quiet")
        self.assert_ok(result)
        report = json.loads(result.stdout)
        self.assertTrue(report["corrected"])
        feet = {contact["foot"] for contact in report["contacts"]}
        self.assertEqual(feet, {"left", "right"})
        self.assertAlmostEqual(report["leg_length"]["target"],
                               0.6 * report["leg_length"]["source"], places=9)

    def test_a_motion_file_after_a_bvh_and_a_missing_amc_are_usage_errors(self):
        extra = run("sample", self.leg, "other.amc", "--times", "0")
        self.assertEqual(extra.returncode, 2, extra.stderr)
        self.assertIn("a BVH file carries its motion", extra.stderr)
        missing = run("fk", os.path.join(self.tmp.name, "x.asf"))
        self.assertEqual(missing.returncode, 2, missing.stderr)
        self.assertIn("missing the AMC motion file", missing.stderr)

    def test_a_broken_bvh_is_located(self):
        broken = os.path.join(self.tmp.name, "broken.bvh")
        with open(broken, "w") as out:
            out.write(LEG_BVH.replace("10 20 30 90 0 0 0 0 0", "10 20 30 90 0 0 0 0"))
        result = run("fk", broken)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertIn("broken.bvh:20:", result.stderr)


class SharedDataBvh(CliTestCase):
    def setUp(self):
        self.cmu = os.path.join(DATA or "", "bvh", "cmu_131_01.bvh")
        if DATA is None or not os.path.isfile(self.cmu):
            self.skipTest(f"no shared BVH data ({self.cmu} is absent)")

    def test_the_cmu_file_inspects_retargets_and_fits(self):
        result = run("inspect", self.cmu, "--json")
        self.assert_ok(result)
        motion = json.loads(result.stdout)["motion"]
        self.assertEqual(motion["frames"], 994)
        self.assertAlmostEqual(motion["fps"], 120.0, places=3)
        with tempfile.TemporaryDirectory() as out:
            amc, asf = os.path.join(out, "short.amc"), os.path.join(out, "short.asf")
            retarget = run("retarget", self.cmu, "--leg-scale", "0.6", "--json", "--quiet",
                           "--out", amc, "--out-asf", asf, timeout=600)
            self.assert_ok(retarget)
            self.assertTrue(json.loads(retarget.stdout)["contacts"])
            # Written as ASF/AMC (the BVH root named "root" there), they read back.
            fk = run("fk", asf, amc, "--frames", "0", "--json")
            self.assert_ok(fk)
            self.assertIn("LeftHip", json.loads(fk.stdout)["bones"])
        fit = run("fit", self.cmu, "--tolerance", "0.05", "--json", timeout=600)
        self.assert_ok(fit)
        self.assertLessEqual(json.loads(fit.stdout)["max_error"], 0.05)


if __name__ == "__main__":
    sys.exit(main(SyntheticBvh, SharedDataBvh))
