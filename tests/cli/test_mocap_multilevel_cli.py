#!/usr/bin/env python3
"""Contract tests of `mocap fit --multilevel`, `mocap sample --levels|--level-weights` and
`mocap plot --multilevel`.

Run: test_mocap_multilevel_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The shared_data group exits 77 (CTest: skipped) when the shared data directory is absent.
"""

import json
import os
import shutil
import sys
import tempfile

from cli_support import DATA, CliTestCase, have_data, main, max_joint_distance, mocap_file, run


class MultilevelCase(CliTestCase):
    def fit(self, tolerance):
        result = run("fit", self.asf, self.amc, "--tolerance", tolerance, "--multilevel", "--json")
        self.assert_ok(result)
        return json.loads(result.stdout)

    def sample(self, *extra):
        result = run("sample", self.asf, self.amc, "--times", "0.1,0.4,0.8", "--json", *extra)
        self.assert_ok(result)
        return json.loads(result.stdout)["samples"]

    def check_fit(self, tolerance):
        report = self.fit(tolerance)
        ml = report["multilevel"]
        self.assertLessEqual(ml["max_error"], tolerance)
        for channel in report["channels"]:
            self.assertIn("levels", channel)
            self.assertGreaterEqual(channel["levels"], 1)
        joints = {j["bone"]: j["levels"] for j in ml["joints"]}
        for channel in report["channels"]:  # a joint needs the most any of its channels needs
            self.assertGreaterEqual(joints[channel["bone"]], channel["levels"])
        most = max(joints.values())
        fewest = min(joints.values())
        self.assertEqual(sorted(ml["most_levels"]), sorted(b for b, n in joints.items() if n == most))
        self.assertEqual(sorted(ml["fewest_levels"]),
                         sorted(b for b, n in joints.items() if n == fewest))
        self.assertGreater(most, fewest)
        # Same JSON as without --multilevel, plus the new fields.
        plain = run("fit", self.asf, self.amc, "--tolerance", tolerance, "--json")
        self.assertEqual(plain.returncode, 0, plain.stderr)
        base = json.loads(plain.stdout)
        self.assertEqual(set(base) | {"multilevel"}, set(report))
        return report

    def check_bands(self, tolerance):
        raw = self.sample()
        full = self.sample("--levels", "0-40", "--tolerance", tolerance)
        low = self.sample("--levels", "0-1", "--tolerance", tolerance)
        weighted = self.sample("--level-weights", "1,1", "--tolerance", tolerance)
        for r, f, lo, w in zip(raw, full, low, weighted):
            self.assertLessEqual(max_joint_distance(f, r), tolerance * 1.0001)
            self.assertEqual(lo, w)  # --levels 0-1 is weights 1,1
        # Low bands only drop the detail: far from the raw pose.
        self.assertGreater(max(max_joint_distance(lo, r) for lo, r in zip(low, raw)),
                           20 * tolerance)

    def check_plot(self):
        out = tempfile.mkdtemp(prefix="mocap-ml-plot-")
        try:
            result = run("plot", self.asf, self.amc, "--out", out, "--multilevel",
                         "--tolerance", "0.05", "--channels", self.channel)
            self.assert_ok(result)
            for name in ["multilevel_levels.csv", "multilevel_joints.csv", "multilevel_edit.csv",
                         "multilevel_loop_seam.csv", "multilevel.gnuplot"]:
                self.assertTrue(os.path.getsize(os.path.join(out, name)) > 0, name)
            with open(os.path.join(out, "multilevel_levels.csv")) as f:
                header = f.readline().strip().split(",")
            self.assertIn(self.channel + ".L0", header)
            self.assertIn(self.channel + ".sum1", header)
            if shutil.which("gnuplot"):
                for png in ["multilevel_joints.png", "multilevel_edit.png",
                            "multilevel_loop_seam.png", f"multilevel_{self.channel}.png"]:
                    self.assertTrue(os.path.getsize(os.path.join(out, png)) > 0, png)
            self.assertIn("single-level: seam position", result.stdout)
            self.assertIn("multilevel  : seam position", result.stdout)
        finally:
            shutil.rmtree(out)


class SyntheticData(MultilevelCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="mocap-ml-")
        result = run("synth", "--out", cls.dir, "--kind", "walk", "--seconds", "2.5")
        assert result.returncode == 0, result.stderr
        cls.asf = os.path.join(cls.dir, "synth.asf")
        cls.amc = os.path.join(cls.dir, "synth_walk.amc")
        cls.channel = "lfemur.rx"

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.dir)

    def test_fit_reports_levels(self):
        self.check_fit(0.01)

    def test_band_limited_sampling(self):
        self.check_bands(0.01)

    def test_plot(self):
        self.check_plot()

    def test_bad_level_options(self):
        for args, needle in [(["--levels", "2-1"], "--levels"), (["--levels", "x"], "--levels"),
                             (["--level-weights", "1,nan"], "--level-weights"),
                             (["--levels", "0", "--level-weights", "1"], "one or the other"),
                             (["--levels", "0", "--mode", "loop"], "--mode fit")]:
            with self.subTest(args=args):
                self.assert_bad_input(run("sample", self.asf, self.amc, "--times", "0.1", *args),
                                      needle)
        self.assert_bad_input(run("fit", self.asf, self.amc, "--tolerance", "-1", "--multilevel"),
                              "tolerance")

    def test_help_mentions_the_options(self):
        self.assertIn("--multilevel", run("fit", "--help").stdout)
        self.assertIn("--levels", run("sample", "--help").stdout)
        self.assertIn("--multilevel", run("plot", "--help").stdout)


class SharedData(MultilevelCase):
    def setUp(self):
        if not have_data():
            self.skipTest(f"shared test data not found at {DATA}; skipping")
        self.asf = mocap_file("cmu_09/09-run.asf")
        self.amc = mocap_file("cmu_09/09_06-run.amc")
        self.channel = "lfemur.rx"

    def test_fit_09_06(self):
        report = self.check_fit(0.05)
        self.assertIn("lfemur", report["multilevel"]["most_levels"])

    def test_bands_09_06(self):
        self.check_bands(0.05)

    def test_plot_09_06(self):
        self.check_plot()


if __name__ == "__main__":
    sys.exit(main(SyntheticData, SharedData))
