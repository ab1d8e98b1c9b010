#!/usr/bin/env python3
"""Contract tests of `mocap retarget` and `mocap sample --retarget`.

Run: test_retarget_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The shared_data group exits 77 (CTest: skipped) when the shared data directory is absent.
"""

import json
import os
import sys
import tempfile

from cli_support import DATA, CliTestCase, have_data, main, mocap_file, run

MM_PER_UNIT = 25.4 / 0.45
PARTS = {"legs": ("lfemur", "ltibia", "rfemur", "rtibia"),
         "arms": ("lhumerus", "lradius", "rhumerus", "rradius"),
         "spine": ("lowerback", "upperback", "thorax", "lowerneck", "upperneck")}
BODY_SCALE = {"legs": 0.6, "arms": 0.7, "spine": 1.3}
BODY_SCALE_FLAGS = ("--leg-scale", "0.6", "--arm-scale", "0.7", "--spine-scale", "1.3")


def bone_lengths(asf_path):
    """{bone name: length} of an ASF file's :bonedata."""
    lengths, name = {}, None
    with open(asf_path) as f:
        for line in f:
            words = line.split()
            if len(words) == 2 and words[0] == "name":
                name = words[1]
            elif len(words) == 2 and words[0] == "length" and name is not None:
                lengths[name] = float(words[1])
    return lengths


class Synthetic(CliTestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        result = run("synth", "--out", cls.tmp.name, "--kind", "walk", "--seconds", "3")
        assert result.returncode == 0, result.stderr
        cls.asf = os.path.join(cls.tmp.name, "synth.asf")
        cls.amc = os.path.join(cls.tmp.name, "synth_walk.amc")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_help(self):
        result = run("retarget", "--help")
        self.assert_ok(result)
        for option in ("--to", "--leg-scale", "--arm-scale", "--spine-scale", "--out", "--json",
                       "--tracks"):
            self.assertIn(option, result.stdout)

    def test_sixty_percent_legs_json_and_written_files(self):
        out_asf = os.path.join(self.tmp.name, "short.asf")
        out_amc = os.path.join(self.tmp.name, "short.amc")
        result = run("retarget", self.asf, self.amc, "--leg-scale", "0.6", "--out-asf", out_asf,
                     "--out", out_amc, "--json")
        self.assert_ok(result)
        report = json.loads(result.stdout)
        self.assertGreater(len(report["contacts"]), 3)
        self.assertGreater(report["max_slide_before_mm"], 3.0)
        self.assertLess(report["max_slide_after_mm"], 1.0)
        for contact in report["contacts"]:
            self.assertAlmostEqual(contact["slide_after_mm"], contact["slide_after"] * MM_PER_UNIT)
            self.assertIn(contact["foot"], ("left", "right"))
        self.assertLessEqual(report["max_step"]["result"], 1.05 * report["max_step"]["source"])
        # The floor figures: per foot and point, per contact, and what the swing lift did.
        ground = report["ground"]
        for key in ("floor", "penetration", "clearance_deficit", "plant_slide", "deviation"):
            self.assertIn(key, ground)
        for side in ("left", "right"):
            for point in ("ankle", "ball", "toe"):
                self.assertLessEqual(ground[side][point]["penetration"], ground["penetration"])
        for contact in report["contacts"]:
            self.assertEqual(set(contact["points"]), {"ankle", "ball", "toe"})
            self.assertGreaterEqual(contact["swing"]["clearance_deficit"], 0.0)
            self.assertEqual(contact["unreachable_handling"],
                             "none" if not contact["unreachable_frames"] else
                             "closest reach within the ASF limits (max_pin_error)")
        self.assertEqual(report["swing_lift"]["frames"], 0)  # --floor is off by default
        # The written pair loads, and --to with the written skeleton gives the same report.
        again = run("retarget", self.asf, self.amc, "--to", out_asf, "--json")
        self.assert_ok(again)
        self.assertEqual(json.loads(again.stdout)["contacts"], report["contacts"])
        self.assert_ok(run("inspect", out_asf, out_amc))
        # sample --retarget serves the corrected motion: equal to sampling the written AMC.
        a = run("sample", self.asf, self.amc, "--retarget", out_asf, "--times", "0,0.5", "--json")
        b = run("sample", out_asf, out_amc, "--times", "0,0.5", "--json")
        self.assert_ok(a)
        self.assert_ok(b)
        sa, sb = json.loads(a.stdout)["samples"], json.loads(b.stdout)["samples"]
        for x, y in zip(sa, sb):
            for bone, tip in x["tips"].items():
                for u, v in zip(tip, y["tips"][bone]):
                    self.assertAlmostEqual(u, v, places=6)

    def test_arms_and_spine_scale_with_the_legs(self):
        out_asf = os.path.join(self.tmp.name, "body.asf")
        out_amc = os.path.join(self.tmp.name, "body.amc")
        result = run("retarget", self.asf, self.amc, *BODY_SCALE_FLAGS, "--out-asf", out_asf,
                     "--out", out_amc, "--json", "--quiet")
        self.assert_ok(result)
        report = json.loads(result.stdout)
        self.assertEqual(report["target"], "leg-scale 0.6 arm-scale 0.7 spine-scale 1.3")
        scaled = report["scaled"]
        self.assertEqual({part: scaled[part] for part in PARTS}, BODY_SCALE)
        self.assertEqual(scaled["bones"], {bone: BODY_SCALE[part]
                                           for part, bones in PARTS.items() for bone in bones})
        # Exactly the named bones change, by their part's factor (ASF text: 6 digits).
        source, written = bone_lengths(self.asf), bone_lengths(out_asf)
        self.assertEqual(set(written), set(source))
        for bone, length in source.items():
            self.assertAlmostEqual(written[bone], length * scaled["bones"].get(bone, 1.0),
                                   places=5, msg=bone)
        self.assertLess(report["max_slide_after"], 1e-6)
        self.assertEqual(report["unreachable_frames"], [])
        # Arms and spine change no channel: the contacts and floor are the legs' alone.
        legs = json.loads(run("retarget", self.asf, self.amc, "--leg-scale", "0.6", "--json",
                              "--quiet").stdout)
        self.assertEqual(report["contacts"], legs["contacts"])
        self.assertEqual(report["ground"], legs["ground"])
        self.assertEqual(legs["scaled"]["bones"], {bone: 0.6 for bone in PARTS["legs"]})
        # `mocap export` takes the same flags and builds the same skeleton and motion.
        exported_amc = os.path.join(self.tmp.name, "body_export.amc")
        exported_asf = os.path.join(self.tmp.name, "body_export.asf")
        self.assert_ok(run("export", self.asf, self.amc, *BODY_SCALE_FLAGS, "--out", exported_amc,
                           "--out-asf", exported_asf, "--quiet"))
        self.assertEqual(bone_lengths(exported_asf), written)
        a = run("sample", out_asf, out_amc, "--times", "0,0.5,1.5", "--json")
        b = run("sample", exported_asf, exported_amc, "--times", "0,0.5,1.5", "--json")
        self.assert_ok(a)
        self.assert_ok(b)
        for x, y in zip(json.loads(a.stdout)["samples"], json.loads(b.stdout)["samples"]):
            for bone, tip in x["tips"].items():
                for u, v in zip(tip, y["tips"][bone]):
                    self.assertAlmostEqual(u, v, places=5)

    def test_bad_scale_factors_name_their_flag(self):
        out = os.path.join(self.tmp.name, "bad.bvh")
        for flag in ("--leg-scale", "--arm-scale", "--spine-scale"):
            for bad in ("0", "-1", "nan"):
                with self.subTest(flag=flag, factor=bad):
                    self.assert_bad_input(run("retarget", self.asf, self.amc, flag, bad),
                                          flag, "positive factor")
                    self.assert_bad_input(run("export", self.asf, self.amc, flag, bad,
                                              "--out", out), flag, "positive factor")
        # With --to, or on a skeleton without the CMU arm bones, nothing is scaled.
        self.assert_bad_input(run("retarget", self.asf, self.amc, "--to", self.asf,
                                  "--spine-scale", "1.3"), "--to", "--spine-scale")
        renamed = {}
        for path in (self.asf, self.amc):
            with open(path) as f:
                text = f.read()
            renamed[path] = os.path.join(self.tmp.name, "no_humerus_" + os.path.basename(path))
            with open(renamed[path], "w") as f:
                f.write(text.replace("lhumerus", "lupperarm"))
        self.assert_bad_input(run("retarget", renamed[self.asf], renamed[self.amc],
                                  "--arm-scale", "0.7"), "cannot scale the arms", "lhumerus")

    def test_naive_skates(self):
        result = run("retarget", self.asf, self.amc, "--leg-scale", "0.6", "--naive", "--json")
        self.assert_ok(result)
        report = json.loads(result.stdout)
        self.assertFalse(report["corrected"])
        self.assertEqual(report["max_slide_after"], report["max_slide_before"])

    def test_bad_input(self):
        self.assert_bad_input(run("retarget", self.asf, self.amc), "--to", "--leg-scale")
        self.assert_bad_input(run("retarget", self.asf, self.amc, "--leg-scale", "-1"), "--leg-scale")
        with open(self.asf) as f:
            text = f.read()
        renamed = os.path.join(self.tmp.name, "renamed.asf")
        with open(renamed, "w") as f:
            f.write(text.replace("lhumerus", "lupperarm"))
        self.assert_bad_input(run("retarget", self.asf, self.amc, "--to", renamed),
                              "lacks bone(s): lhumerus", "lupperarm")
        self.assert_bad_input(run("retarget", self.asf, self.amc, "--leg-scale", "1e-300"))


class SharedData(CliTestCase):
    def setUp(self):
        if not have_data():
            self.skipTest(f"shared test data not found at {DATA}; skipping")

    def retarget_planted(self, asf, amc, leg_scale):
        """Retargets onto scaled legs; every plant must hold (< 1 mm, no frame out of reach)."""
        result = run("retarget", mocap_file(asf), mocap_file(amc), "--leg-scale", leg_scale,
                     "--json")
        self.assert_ok(result)
        report = json.loads(result.stdout)
        self.assertLess(report["max_slide_after_mm"], 1.0)
        self.assertEqual(report["unreachable_frames"], [])
        return report

    def test_cmu_run_and_walk_sixty_percent(self):
        for asf, amc in (("cmu_09/09-run.asf", "cmu_09/09_06-run.amc"),
                         ("cmu_02/02.asf", "cmu_02/02_01.amc")):
            with self.subTest(amc=amc):
                self.retarget_planted(asf, amc, "0.6")

    def test_cmu_walk_onto_another_subject_keeps_the_floor(self):
        # 02_01 onto subject 09's skeleton: no foot point under the source's floor (1 mm), and
        # the ground tracks name every point of source, naive and result.
        with tempfile.TemporaryDirectory() as tmp:
            tracks = os.path.join(tmp, "ground.csv")
            result = run("retarget", mocap_file("cmu_02/02.asf"), mocap_file("cmu_02/02_01.amc"),
                         "--to", mocap_file("cmu_09/09-run.asf"), "--ground-tracks", tracks,
                         "--floor", "--json")
            self.assert_ok(result)
            report = json.loads(result.stdout)
            self.assertLess(report["ground"]["penetration"] * MM_PER_UNIT, 1.0)
            self.assertGreater(report["swing_lift"]["frames"], 0)
            self.assertEqual(report["unreachable_frames"], [])
            with open(tracks) as f:
                header = f.readline().strip().split(",")
                rows = f.readlines()
            self.assertIn("left_toe_after_y", header)
            self.assertIn("right_ankle_source_x", header)
            self.assertEqual(len(rows), 343)

    def test_cmu_walks_ten_percent(self):
        # The toe-offs the limits held short of their pins (3.9 and 2.6 mm before) are met
        # within the ASF limits; 02_01 needs the held-foot root rounds.
        for asf, amc, rounds in (("cmu_02/02.asf", "cmu_02/02_01.amc", 2),
                                 ("cmu_07/07-walk.asf", "cmu_07/07_05-walk.amc", 1)):
            with self.subTest(amc=amc):
                report = self.retarget_planted(asf, amc, "0.1")
                self.assertEqual(report["limits_relaxed"]["frames"], 0)
                self.assertGreaterEqual(report["rounds"], rounds)


if __name__ == "__main__":
    sys.exit(main(Synthetic, SharedData))
