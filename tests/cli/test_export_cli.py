#!/usr/bin/env python3
"""Contract tests of `mocap export`: the written BVH, ASF/AMC and CSV files read back (through
`mocap fk`) to the world joint positions of what was exported, within 1e-6 of the skeleton's
size at every frame; loops keep travelling; bad input is refused.

Run: test_export_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The shared_data group exits 77 (CTest: skipped) when the shared data directory is absent.
"""

import csv
import json
import math
import os
import sys
import tempfile
import unittest

from cli_support import DATA, CliTestCase, distance, have_data, main, mocap_file, run

BOUND = 1e-6  # of the skeleton's size


def fk(case, *files):
    """Every frame of `mocap fk FILES --json`: [{"root": [...], "tips": {...}}]."""
    result = run("fk", *files, "--json")
    case.assert_ok(result)
    return json.loads(result.stdout)["frames"]


def size_of(frames):
    """Diagonal of the box around the root and every tip of the first frame."""
    points = [frames[0]["root"], *frames[0]["tips"].values()]
    low = [min(p[k] for p in points) for k in range(3)]
    high = [max(p[k] for p in points) for k in range(3)]
    return distance(low, high)


def max_joint_error(expected, read):
    """Largest distance over frames of a joint of `expected` from the same joint of `read`.

    A BVH read back has the written bones by name; where a joint had several children the
    reader hangs each from a link bone "<joint>:<child>" that ends at the joint's tip, so the tip
    of such a bone is compared with the tips of its link bones."""
    assert len(expected) == len(read), (len(expected), len(read))
    worst = 0.0
    for a, b in zip(expected, read):
        worst = max(worst, distance(a["root"], b["root"]))
        for bone, tip in a["tips"].items():
            for name in read_names(bone, a["tips"], b["tips"]):
                worst = max(worst, distance(tip, b["tips"][name]))
    return worst


def read_names(bone, expected_tips, read_tips):
    """The bones of a read-back pose whose tips are `bone`'s tip: its link bones when the reader
    added them (not already in what was written), else the bone itself."""
    links = [name for name in read_tips
             if name.startswith(bone + ":") and name not in expected_tips]
    return links or [bone]


# Joint names with spaces, which BVH holds (the rest of the line) and ASF cannot.
SPACED_BVH = """HIERARCHY
ROOT Hips
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
	JOINT Left Upper Arm
	{
		OFFSET 1 2 0
		CHANNELS 3 Zrotation Xrotation Yrotation
		End Site
		{
			OFFSET 0 -3 0
		}
	}
}
MOTION
Frames: 3
Frame Time: 0.04
0 10 0 0 0 0 10 20 30
1 10 0 90 45 10 -40 90 15
2 10 0 180 90 20 -90 100 0
"""


def bvh_root_positions(path):
    """(x, y, z) of the root's position channels in every frame line of a BVH file."""
    with open(path) as f:
        lines = f.read().splitlines()
    start = lines.index("MOTION") + 3
    return [tuple(float(v) for v in line.split()[:3]) for line in lines[start:] if line.strip()]


class ExportCase(CliTestCase):
    def export(self, *args):
        result = run("export", *args, "--json")
        self.assert_ok(result)
        self.assert_python_json_format(result.stdout)
        return json.loads(result.stdout)

    def assert_round_trip(self, expected, read, what):
        self.assertEqual(len(read), len(expected), what)
        error = max_joint_error(expected, read)
        self.assertLess(error, BOUND * size_of(expected), f"{what}: joints off by {error}")


class Synthetic(ExportCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        result = run("synth", "--out", cls.tmp.name, "--kind", "run", "--seconds", "3")
        assert result.returncode == 0, result.stderr
        cls.asf = os.path.join(cls.tmp.name, "synth.asf")
        cls.amc = os.path.join(cls.tmp.name, "synth_run.amc")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.tmp.name, name)

    def test_help(self):
        result = run("export", "--help")
        self.assert_ok(result)
        for option in ("--format", "--mode", "--cycles", "--seconds", "--rate", "--to",
                       "--leg-scale", "--out", "--out-asf", "--json"):
            self.assertIn(option, result.stdout)

    def test_asf_amc_to_bvh_reads_back_to_the_same_joints(self):
        out = self.path("raw.bvh")
        summary = self.export(self.asf, self.amc, "--format", "bvh", "--out", out)
        self.assertEqual(summary["frames"], 360)
        self.assertEqual(summary["rate"], 120.0)
        with open(out) as f:
            text = f.read()
        self.assertTrue(text.startswith("HIERARCHY\nROOT root\n"))
        self.assertIn("Frames: 360\nFrame Time: 0.008333333333333333\n", text)
        self.assert_round_trip(fk(self, self.asf, self.amc), fk(self, out), "ASF/AMC -> BVH")

    def test_bvh_to_asf_amc_reads_back_to_the_same_joints(self):
        bvh = self.path("source.bvh")
        self.export(self.asf, self.amc, "--out", bvh)
        amc = self.path("from_bvh.amc")
        summary = self.export(bvh, "--format", "amc", "--out", amc)
        asf = self.path("from_bvh.asf")
        self.assertEqual(summary["out_asf"], asf)
        self.assert_round_trip(fk(self, bvh), fk(self, asf, amc), "BVH -> ASF/AMC")
        # And once more to BVH: the same joints again.
        again = self.path("again.bvh")
        self.export(asf, amc, "--out", again)
        self.assert_round_trip(fk(self, bvh), fk(self, again), "BVH -> ASF/AMC -> BVH")

    def test_three_loop_cycles_keep_travelling(self):
        out = self.path("loop.bvh")
        summary = self.export(self.asf, self.amc, "--mode", "loop", "--loop", "auto",
                              "--cycles", "3", "--out", out)
        self.assertAlmostEqual(summary["cycles"], 3.0)
        self.assertAlmostEqual(summary["duration"], 3 * summary["period"])
        stride = math.hypot(summary["stride"][0], summary["stride"][2])
        self.assertGreater(stride, 1.0)
        roots = bvh_root_positions(out)
        self.assertEqual(len(roots), summary["frames"])
        travel = max(math.hypot(r[0] - roots[0][0], r[2] - roots[0][2]) for r in roots)
        self.assertGreater(travel, 2.5 * stride, "the root must move on past one cycle")
        # The CSV of the same export: the same root positions, and fk of the BVH matches its
        # world columns.
        table = self.path("loop.csv")
        self.export(self.asf, self.amc, "--mode", "loop", "--cycles", "3", "--out", table)
        with open(table) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), len(roots))
        read = fk(self, out)
        bones = [name[:-len(".tip.x")] for name in rows[0] if name.endswith(".tip.x")]
        worst = 0.0
        for row, frame in zip(rows, read):
            worst = max(worst, distance([float(row[f"root.{k}"]) for k in "xyz"], frame["root"]))
            written = {bone: [float(row[f"{bone}.tip.{k}"]) for k in "xyz"] for bone in bones}
            for bone, tip in written.items():
                if bone == "root":
                    continue  # fk lists the root's position, not its tip
                for name in read_names(bone, written, frame["tips"]):
                    worst = max(worst, distance(tip, frame["tips"][name]))
        self.assertLess(worst, BOUND * size_of(read))

    def test_seconds_and_rate_choose_the_frames(self):
        out = self.path("loop_seconds.amc")
        summary = self.export(self.asf, self.amc, "--mode", "loop", "--seconds", "2",
                              "--rate", "30", "--out", out)
        self.assertEqual(summary["frames"], 61)
        self.assertEqual(len(fk(self, summary["out_asf"], out)), 61)

    def test_fit_mode_bvh_matches_its_csv(self):
        bvh, table = self.path("fit.bvh"), self.path("fit.csv")
        self.export(self.asf, self.amc, "--mode", "fit", "--tolerance", "0.05", "--out", bvh)
        self.export(self.asf, self.amc, "--mode", "fit", "--tolerance", "0.05", "--out", table)
        with open(table) as f:
            rows = list(csv.DictReader(f))
        read = fk(self, bvh)
        raw = fk(self, self.asf, self.amc)
        worst = worst_vs_raw = 0.0
        for row, frame, raw_frame in zip(rows, read, raw):
            for bone, tip in raw_frame["tips"].items():
                written = [float(row[f"{bone}.tip.{k}"]) for k in "xyz"]
                worst_vs_raw = max(worst_vs_raw, distance(written, tip))
                for name in read_names(bone, raw_frame["tips"], frame["tips"]):
                    worst = max(worst, distance(written, frame["tips"][name]))
        self.assertLess(worst, BOUND * size_of(read))
        self.assertLess(worst_vs_raw, 0.05 * 1.01)  # the fit, not the raw frames
        self.assertGreater(worst_vs_raw, 0.0)

    def test_retargeted_export_is_the_shorter_skeleton(self):
        bvh, amc = self.path("short.bvh"), self.path("short.amc")
        self.export(self.asf, self.amc, "--leg-scale", "0.6", "--out", bvh)
        self.export(self.asf, self.amc, "--leg-scale", "0.6", "--out", amc)
        short = fk(self, self.path("short.asf"), amc)
        self.assert_round_trip(short, fk(self, bvh), "retargeted ASF/AMC vs BVH")
        # The hips are lower than the source's.
        source = fk(self, self.asf, self.amc)
        self.assertLess(short[0]["root"][1], source[0]["root"][1] - 1.0)

    def test_a_retargeted_loop_keeps_the_source_cycle(self):
        """As mocapd serves it (docs/retargeting.md "Loops"): the same period, a shorter stride."""
        looped = ["--mode", "loop", "--loop", "auto"]
        source = self.export(self.asf, self.amc, *looped, "--out", self.path("source_loop.csv"))
        for scale in ("0.1", "0.6"):
            short = self.export(self.asf, self.amc, *looped, "--leg-scale", scale,
                                "--out", self.path(f"short_loop_{scale}.csv"))
            self.assertEqual(short["period"], source["period"], scale)
            # The stride is the source's scaled by the root (docs/retargeting.md: within 1 %).
            retargeted = run("retarget", self.asf, self.amc, "--leg-scale", scale, "--json")
            self.assert_ok(retargeted)
            k = json.loads(retargeted.stdout)["root_scale"]
            stride = math.hypot(short["stride"][0], short["stride"][2])
            expected = k * math.hypot(source["stride"][0], source["stride"][2])
            self.assertLess(abs(stride - expected), 0.01 * expected, (scale, stride, expected))

    def test_spaced_bvh_names_survive_bvh_and_are_refused_by_asf(self):
        source = self.path("spaced.bvh")
        with open(source, "w") as f:
            f.write(SPACED_BVH)
        out = self.path("spaced_out.bvh")
        self.export(source, "--out", out)
        with open(out) as f:
            self.assertIn("JOINT Left Upper Arm\n", f.read())
        self.assert_round_trip(fk(self, source), fk(self, out), "BVH -> BVH with spaced names")
        self.assert_bad_input(run("export", source, "--out", self.path("spaced.amc")),
                              "cannot write ASF/AMC", "Left Upper Arm")

    def test_bad_input(self):
        out = self.path("bad.bvh")
        self.assert_bad_input(run("export", self.asf, self.amc, "--cycles", "2", "--out", out),
                              "--cycles")
        self.assert_bad_input(run("export", self.asf, self.amc, "--out-asf", self.path("x.asf"),
                                  "--out", out), "--out-asf")
        self.assert_bad_input(run("export", self.asf, self.amc, "--out", self.path("x.txt")),
                              "--format", ".bvh")
        self.assert_bad_input(run("export", self.asf, self.amc, "--rate", "0", "--out", out),
                              "--rate")
        # --out next to its own skeleton would replace it with the written ASF.
        with open(self.asf) as f:
            before = f.read()
        self.assert_bad_input(run("export", self.asf, self.amc, "--out",
                                  self.path("synth.amc")), "refusing to overwrite", self.asf)
        with open(self.asf) as f:
            self.assertEqual(f.read(), before)


class SharedData(ExportCase):
    @classmethod
    def setUpClass(cls):
        if not have_data():
            raise unittest.SkipTest(f"shared data directory absent ({DATA}): CMU clips skipped")
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_cmu_run_asf_amc_to_bvh(self):
        asf, amc = mocap_file("cmu_09/09-run.asf"), mocap_file("cmu_09/09_06-run.amc")
        out = os.path.join(self.tmp.name, "09_06.bvh")
        self.export(asf, amc, "--out", out)
        self.assert_round_trip(fk(self, asf, amc), fk(self, out), "CMU 09_06 ASF/AMC -> BVH")

    def test_cmu_bvh_to_asf_amc(self):
        bvh = os.path.join(DATA, "bvh", "cmu_131_01.bvh")
        if not os.path.isfile(bvh):
            self.skipTest(f"{bvh} absent")
        amc = os.path.join(self.tmp.name, "131_01.amc")
        self.export(bvh, "--out", amc)
        self.assert_round_trip(fk(self, bvh), fk(self, os.path.join(self.tmp.name, "131_01.asf"),
                                                  amc), "CMU 131_01 BVH -> ASF/AMC")

    def test_cmu_kick_loop_exports_the_kick_every_cycle(self):
        """10_01's loop closes through a synthesised transition: exported like any other loop,
        three cycles in BVH read back to the CSV's joints, the root travels on, and the kicking
        foot rises to the recording's height in every cycle."""
        asf, amc = mocap_file("cmu_10/10.asf"), mocap_file("cmu_10/10_01.amc")
        out = os.path.join(self.tmp.name, "kick.bvh")
        table = os.path.join(self.tmp.name, "kick.csv")
        summary = self.export(asf, amc, "--mode", "loop", "--loop", "auto", "--cycles", "3",
                              "--out", out)
        self.export(asf, amc, "--mode", "loop", "--loop", "auto", "--cycles", "3", "--out", table)
        with open(table) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), summary["frames"])
        read = fk(self, out)
        self.assertEqual(len(read), len(rows))
        worst = max(distance([float(row[f"rtoes.tip.{k}"]) for k in "xyz"],
                             frame["tips"]["rtoes"]) for row, frame in zip(rows, read))
        self.assertLess(worst, BOUND * size_of(read), "BVH and CSV disagree")
        stride = math.hypot(summary["stride"][0], summary["stride"][2])
        roots = [(float(row["root.x"]), float(row["root.z"])) for row in rows]
        travel = math.hypot(roots[-1][0] - roots[0][0], roots[-1][1] - roots[0][1])
        self.assertGreater(travel, 1.5 * stride, "the root must move on past one cycle")
        recorded = max(frame["tips"]["rtoes"][1] for frame in fk(self, asf, amc))
        per_cycle = (len(rows) - 1) // 3
        for cycle in range(3):
            cycle_rows = rows[cycle * per_cycle:(cycle + 1) * per_cycle]
            peak = max(float(row["rtoes.tip.y"]) for row in cycle_rows)
            self.assertGreater(peak, 0.9 * recorded, f"no kick in cycle {cycle}")


if __name__ == "__main__":
    sys.exit(main(Synthetic, SharedData))
