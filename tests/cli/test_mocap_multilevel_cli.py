#!/usr/bin/env python3
"""Contract tests of `mocap fit --multilevel`, `mocap sample --levels|--level-weights` and
`mocap plot --multilevel`.

Run: test_mocap_multilevel_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The shared_data group exits 77 (CTest: skipped) when the shared data directory is absent.
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

MOCAP = None
DATA = None


def run(*args, timeout=300):
    return subprocess.run([MOCAP, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def have_data():
    return DATA is not None and os.path.isdir(os.path.join(DATA, "mocap"))


def max_joint_distance(a, b):
    def d(p, q):
        return math.sqrt(sum((x - y) ** 2 for x, y in zip(p, q)))
    worst = d(a["root"], b["root"])
    for bone, tip in b["tips"].items():
        worst = max(worst, d(a["tips"][bone], tip))
    return worst


class MultilevelCase(unittest.TestCase):
    def fit(self, tolerance):
        result = run("fit", self.asf, self.amc, "--tolerance", tolerance, "--multilevel", "--json")
        self.assertEqual(result.returncode, 0, result.stderr)
        return json.loads(result.stdout)

    def sample(self, *extra):
        result = run("sample", self.asf, self.amc, "--times", "0.1,0.4,0.8", "--json", *extra)
        self.assertEqual(result.returncode, 0, result.stderr)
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
            self.assertEqual(result.returncode, 0, result.stderr)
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
            result = run("sample", self.asf, self.amc, "--times", "0.1", *args)
            self.assertEqual(result.returncode, 2, args)
            self.assertIn(needle, result.stderr, args)
        result = run("fit", self.asf, self.amc, "--tolerance", "-1", "--multilevel")
        self.assertEqual(result.returncode, 2)
        self.assertIn("tolerance", result.stderr)

    def test_help_mentions_the_options(self):
        self.assertIn("--multilevel", run("fit", "--help").stdout)
        self.assertIn("--levels", run("sample", "--help").stdout)
        self.assertIn("--multilevel", run("plot", "--help").stdout)


class SharedData(MultilevelCase):
    def setUp(self):
        if not have_data():
            self.skipTest(f"shared test data not found at {DATA}; skipping")
        self.asf = os.path.join(DATA, "mocap", "cmu_09", "09-run.asf")
        self.amc = os.path.join(DATA, "mocap", "cmu_09", "09_06-run.amc")
        self.channel = "lfemur.rx"

    def test_fit_09_06(self):
        report = self.check_fit(0.05)
        self.assertIn("lfemur", report["multilevel"]["most_levels"])

    def test_bands_09_06(self):
        self.check_bands(0.05)

    def test_plot_09_06(self):
        self.check_plot()


def main():
    global MOCAP, DATA
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--mocap", required=True, help="path of the mocap binary")
    parser.add_argument("--data", default=None, help="shared data directory")
    parser.add_argument("--group", choices=["synthetic", "shared_data", "all"], default="all")
    args, _ = parser.parse_known_args()
    MOCAP = os.path.abspath(args.mocap)
    DATA = os.environ.get("MOCAP_SHARED_DATA_DIR") or args.data
    if DATA:
        DATA = os.path.abspath(DATA)
    loader = unittest.TestLoader()
    suite = unittest.TestSuite()
    if args.group in ("synthetic", "all"):
        suite.addTests(loader.loadTestsFromTestCase(SyntheticData))
    if args.group in ("shared_data", "all"):
        suite.addTests(loader.loadTestsFromTestCase(SharedData))
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    if not result.wasSuccessful():
        return 1
    if result.testsRun > 0 and len(result.skipped) == result.testsRun:
        return 77
    return 0


if __name__ == "__main__":
    sys.exit(main())
