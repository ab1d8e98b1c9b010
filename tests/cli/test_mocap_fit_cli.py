#!/usr/bin/env python3
"""Contract tests of `mocap fit`, `mocap loop`, `mocap sample --mode fit|loop` and `mocap plot`.

Run: test_mocap_fit_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The shared_data group exits 77 (CTest: skipped) when the shared data directory is absent.
"""

import json
import math
import os
import shutil
import sys
import tempfile

from cli_support import (DATA, CliTestCase, distance, have_data, main, max_joint_distance,
                         mocap_file, run)

FIT_KEYS = ["tolerance", "max_error", "rms_error", "control_points", "raw_values", "bytes",
            "raw_bytes", "channels"]
CHANNEL_KEYS = ["bone", "dof", "control_points", "max_error"]
LOOP_KEYS = ["start_frame", "end_frame", "period_s", "stride", "yaw_per_cycle_deg", "score",
             "seam", "seam_raw_median", "seam_naive_cut", "seam_heading_yaw_deg", "seam_blend_s",
             "action", "warning", "note", "seam_ratio", "transition"]
SEAM_KEYS = ["position", "velocity", "acceleration"]
FIT_PNGS = ["fit_channels.png", "fit_error.png"]
LOOP_PNGS = ["loop_path.png", "loop_feet.png", "loop_seam.png"]


def read_csv(path):
    with open(path) as f:
        lines = f.read().splitlines()
    header = lines[0].split(",")
    return header, [line.split(",") for line in lines[1:]]


class FitLoopTestCase(CliTestCase):
    """Checks shared by the synthetic and the real clips."""

    def json_of(self, result):
        self.assert_ok(result)
        stripped = result.stdout.rstrip("\n")
        self.assertEqual(json.dumps(json.loads(stripped)), stripped, "not Python json.dumps form")
        return json.loads(stripped)

    def skeleton_channels(self, asf, amc):
        info = self.json_of(run("inspect", asf, amc, "--json"))
        channels = [(b["name"], dof) for b in info["skeleton"]["bones"] for dof in b["dofs"]]
        return channels, info["motion"]["frames"]

    def check_fit(self, asf, amc, tolerance):
        report = self.json_of(run("fit", asf, amc, "--tolerance", tolerance, "--json"))
        self.assertEqual(list(report), FIT_KEYS)
        channels, frames = self.skeleton_channels(asf, amc)
        self.assertEqual(report["tolerance"], tolerance)
        self.assertGreater(report["max_error"], 0.0)
        self.assertLessEqual(report["max_error"], tolerance)
        self.assertLessEqual(report["rms_error"], report["max_error"])
        self.assertGreater(report["rms_error"], 0.0)
        self.assertEqual(report["raw_values"], frames * len(channels))
        self.assertEqual(report["raw_bytes"], 4 * report["raw_values"])
        self.assertGreater(report["control_points"], 0)
        self.assertLessEqual(report["control_points"], report["raw_values"])
        # Quantized artefact: a 13-byte descriptor per channel plus the packed codes.
        self.assertGreater(report["bytes"], 13 * len(channels))
        self.assertLess(report["bytes"], report["raw_bytes"])
        self.assertEqual(len(report["channels"]), len(channels))
        self.assertEqual([(c["bone"], c["dof"]) for c in report["channels"]], channels)
        for channel in report["channels"]:
            self.assertEqual(list(channel), CHANNEL_KEYS)
            self.assertGreaterEqual(channel["control_points"], 4)  # a cubic needs 4
            self.assertLessEqual(channel["control_points"], frames + 2)
            self.assertGreaterEqual(channel["max_error"], 0.0)
        self.assertEqual(sum(c["control_points"] for c in report["channels"]),
                         report["control_points"])
        return report

    def check_fit_samples_near_fk(self, asf, amc, tolerance, frames):
        fk = self.json_of(run("fk", asf, amc, "--frames", ",".join(map(str, frames)), "--json"))
        times = ",".join(repr(f / 120) for f in frames)
        sampled = self.json_of(run("sample", asf, amc, "--mode", "fit", "--tolerance", tolerance,
                                   "--times", times, "--json"))
        raw = self.json_of(run("sample", asf, amc, "--mode", "raw", "--times", times, "--json"))
        self.assertEqual(list(sampled), list(raw))
        self.assertEqual(sampled["bones"], fk["bones"])
        worst = 0.0
        for sample, frame in zip(sampled["samples"], fk["frames"]):
            self.assertEqual(list(sample), ["time", "root", "tips"])
            self.assertEqual(list(sample["tips"]), list(frame["tips"]))
            worst = max(worst, max_joint_distance(sample, frame))
        # sample --mode fit evaluates with FittedWorldJob (float lanes, within 1e-4 of the double
        # reference the bound is measured with: docs/splines.md).
        self.assertLessEqual(worst, tolerance + 1e-4)
        self.assertGreater(worst, 0.0)  # a fit, not the raw frames
        return worst

    def check_loop(self, asf, amc, window):
        report = self.json_of(run("loop", asf, amc, "--loop", window, "--json"))
        self.assertEqual(list(report), LOOP_KEYS)
        _, frames = self.skeleton_channels(asf, amc)
        self.assertLess(report["start_frame"], report["end_frame"])
        self.assertLess(report["end_frame"], frames)
        self.assertGreaterEqual(report["end_frame"] - report["start_frame"], 12)
        self.assertAlmostEqual(report["period_s"],
                               (report["end_frame"] - report["start_frame"]) / 120, places=12)
        self.assertEqual(len(report["stride"]), 3)
        self.assertEqual(report["stride"][1], 0.0)
        self.assertGreaterEqual(report["score"], 0.0)
        self.assertLess(abs(report["yaw_per_cycle_deg"]), 180.0)
        for key in ("seam", "seam_raw_median", "seam_naive_cut"):
            self.assertEqual(list(report[key]), SEAM_KEYS)
            for value in report[key].values():
                self.assertTrue(math.isfinite(value) and value >= 0.0, f"{key}: {value}")
        self.assertTrue(math.isfinite(report["seam_heading_yaw_deg"]))
        self.assertEqual(len(report["seam_blend_s"]), 2)
        for value in report["seam_blend_s"]:
            self.assertGreaterEqual(value, 0.0)
        self.assertLessEqual(sum(report["seam_blend_s"]), report["period_s"] + 1e-12)
        return report

    def loop_roots(self, asf, amc, window, times):
        result = run("sample", asf, amc, "--mode", "loop", "--loop", window, "--times",
                     ",".join(repr(t) for t in times), "--json")
        sampled = self.json_of(result)
        self.assertEqual([s["time"] for s in sampled["samples"]], times)
        return [s["root"] for s in sampled["samples"]]

    def check_loop_travels(self, asf, amc, window, report):
        """The root keeps moving: the distance from the start at k periods grows linearly."""
        period = report["period_s"]
        cycles = list(range(11))
        roots = self.loop_roots(asf, amc, window, [k * period for k in cycles])
        stride = math.hypot(report["stride"][0], report["stride"][2])
        self.assertGreater(stride, 1.0)
        distances = [math.hypot(r[0] - roots[0][0], r[2] - roots[0][2]) for r in roots]
        for k in cycles[1:]:
            self.assertGreater(distances[k], distances[k - 1])
            # Straight up to the small yaw per cycle: a chord of a wide circle.
            self.assertAlmostEqual(distances[k] / (k * stride), 1.0, delta=0.05)
        # Each cycle starts at the same height.
        for root in roots:
            self.assertAlmostEqual(root[1], roots[0][1], delta=1e-6)
        return distances

    def check_plot(self, asf, amc, *extra, expect_loop=True):
        with tempfile.TemporaryDirectory() as out:
            result = run("plot", asf, amc, "--out", out, *extra)
            self.assert_ok(result)
            files = set(os.listdir(out))
            csvs = {"fit.csv", "fit_channels.csv", "plots.gnuplot"}
            if expect_loop:
                csvs |= {"loop.csv", "loop_seam.csv"}
            self.assertTrue(csvs <= files, f"missing {csvs - files}")
            channels, frames = self.skeleton_channels(asf, amc)
            header, rows = read_csv(os.path.join(out, "fit.csv"))
            self.assertEqual(len(header), 2 + 2 * len(channels) + 1)
            self.assertEqual(header[-1], "world_error")
            self.assertEqual(len(rows), frames)
            header, rows = read_csv(os.path.join(out, "fit_channels.csv"))
            self.assertEqual(len(rows), len(channels))
            if expect_loop:
                header, rows = read_csv(os.path.join(out, "loop.csv"))
                self.assertEqual(header[:7], ["time", "cycle", "phase", "root.x", "root.y",
                                              "root.z", "heading_deg"])
                self.assertGreater(len(rows), 12)
            pngs = FIT_PNGS + (LOOP_PNGS if expect_loop else [])
            if shutil.which("gnuplot"):
                for png in pngs:
                    path = os.path.join(out, png)
                    self.assertTrue(os.path.isfile(path), f"{png} not rendered")
                    with open(path, "rb") as f:
                        self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", png)
                    self.assertGreater(os.path.getsize(path), 2000, png)
            else:
                self.assertIn("gnuplot", result.stdout)
            return result


class SyntheticData(FitLoopTestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = cls.tmp.name
        result = run("synth", "--out", cls.dir, "--kind", "run", "--seconds", "2.2")
        assert result.returncode == 0, result.stderr
        cls.asf = os.path.join(cls.dir, "synth.asf")
        cls.amc = os.path.join(cls.dir, "synth_run.amc")
        with open(cls.amc) as f:
            lines = f.read().splitlines()
        first = lines.index("1")
        second = lines.index("2")
        # One frame only: header and frame 1.
        cls.one_frame = os.path.join(cls.dir, "one_frame.amc")
        with open(cls.one_frame, "w") as f:
            f.write("\n".join(lines[:second]) + "\n")
        # The same run rising 30 units per second: no pose repeats, nothing is loopable.
        cls.rising = os.path.join(cls.dir, "rising.amc")
        out, frame = [], -1
        for number, line in enumerate(lines):
            if number >= first and line.strip().isdigit():
                frame += 1
            fields = line.split()
            if fields and fields[0] == "root" and frame >= 0:
                fields[2] = repr(float(fields[2]) + 30.0 * frame / 120)
                line = " ".join(fields)
            out.append(line)
        with open(cls.rising, "w") as f:
            f.write("\n".join(out) + "\n")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_fit_json(self):
        loose = self.check_fit(self.asf, self.amc, 0.05)
        tight = self.check_fit(self.asf, self.amc, 0.002)
        self.assertGreater(tight["control_points"], loose["control_points"])
        self.assertLess(loose["control_points"], loose["raw_values"] / 2)  # smooth gait: compact

    def test_fit_text_table(self):
        result = run("fit", self.asf, self.amc, "--tolerance", "0.01")
        self.assert_ok(result)
        self.assertIn("world error", result.stdout)
        self.assertIn("lfemur", result.stdout)
        self.assertIn("control points", result.stdout)

    def test_sample_fit_within_tolerance_of_fk(self):
        self.check_fit_samples_near_fk(self.asf, self.amc, 0.01, [0, 1, 17, 100, 200, 263])

    def test_sample_fit_rejects_times_outside_the_clip(self):
        self.assert_bad_input(run("sample", self.asf, self.amc, "--mode", "fit", "--tolerance",
                                  "0.01", "--times", "3"), "outside")

    def test_loop_json_and_explicit_window(self):
        auto = self.check_loop(self.asf, self.amc, "auto")
        self.assertGreater(auto["stride"][2], 10.0)  # the synthetic run goes along +z
        window = f"{auto['start_frame']}:{auto['end_frame']}"
        explicit = self.check_loop(self.asf, self.amc, window)
        # The same loop; only auto says (in a note, not a warning) that the run's action fills
        # the clip.
        self.assertIn("the whole clip", auto.pop("note"))
        self.assertIsNone(auto.pop("warning"))
        self.assertIsNone(explicit.pop("note"))
        self.assertIsNone(explicit.pop("warning"))
        self.assertEqual(explicit, auto)
        other = self.check_loop(self.asf, self.amc, "10:120")
        self.assertEqual((other["start_frame"], other["end_frame"]), (10, 120))
        # The loop's seam moves like an ordinary frame; cutting back is no better.
        self.assertLessEqual(auto["seam"]["velocity"],
                             2 * auto["seam_raw_median"]["velocity"] + 1e-6)

    def test_loop_text(self):
        result = run("loop", self.asf, self.amc, "--loop", "auto")
        self.assert_ok(result)
        self.assertIn("period", result.stdout)
        self.assertIn("naive cut", result.stdout)

    def test_sample_loop_travels_over_ten_cycles(self):
        report = self.check_loop(self.asf, self.amc, "auto")
        self.check_loop_travels(self.asf, self.amc, "auto", report)

    def test_sample_loop_accepts_far_times_and_tolerance(self):
        roots = self.loop_roots(self.asf, self.amc, "auto", [0.0, 100.0, 1000.5])
        self.assertGreater(roots[2][2], roots[1][2])
        self.assertGreater(roots[1][2], roots[0][2])
        result = run("sample", self.asf, self.amc, "--mode", "loop", "--loop", "auto",
                     "--tolerance", "0.01", "--times", "0,5", "--json")
        self.json_of(result)

    def test_sample_loop_starts_at_the_window_start(self):
        """t = 0 is the cycle start: the seam pose, the cross-fade of frame A with frame B.

        The loop plays L(k) = (1 - beta(k)) q(B + k) + beta(k) q(A + k) around the seam
        (docs/looping.md), so at t = 0 each joint is (1 - beta(0)) of its A/B mismatch from
        frame A, and one period later beta(0) of it from frame B, where the mismatch M_j is
        frame B's joint minus frame A's carried onto B's root placement by the cycle's turn.
        """
        a, b = 20, 130
        report = self.check_loop(self.asf, self.amc, f"{a}:{b}")
        self.assertEqual((report["start_frame"], report["end_frame"]), (a, b))
        period = report["period_s"]
        fk = self.json_of(run("fk", self.asf, self.amc, "--frames", f"{a},{b}", "--json"))
        frame_a, frame_b = fk["frames"]
        samples = self.json_of(run("sample", self.asf, self.amc, "--mode", "loop", "--loop",
                                   f"{a}:{b}", "--times", f"0,{period!r}", "--json"))["samples"]
        before, after = (s * 120 for s in report["seam_blend_s"])
        u = before / (before + after)
        beta = u * u * u * (10 - 15 * u + 6 * u * u)  # the quintic smoothstep at the seam
        yaw = math.radians(report["yaw_per_cycle_deg"])

        def carried(p):  # frame A's placement onto frame B's: the cycle's rigid step
            ra, rb = frame_a["root"], frame_b["root"]
            dx, dz = p[0] - ra[0], p[2] - ra[2]
            return [rb[0] + dx * math.cos(yaw) + dz * math.sin(yaw), p[1],
                    rb[2] - dx * math.sin(yaw) + dz * math.cos(yaw)]

        # 1.25: the blend is linear in channels, not in world space; 0.25 units: the curve
        # fit's reach at the default tolerances (test_loop_fidelity.cpp bounds both exactly).
        fit = 0.25
        joints = ["root"] + list(frame_a["tips"])
        def joint(pose, name):
            return pose["root"] if name == "root" else pose["tips"][name]
        worst_a = 0.0
        for name in joints:
            mismatch = distance(joint(frame_b, name), carried(joint(frame_a, name)))
            from_a = distance(joint(samples[0], name), joint(frame_a, name))
            from_b = distance(joint(samples[1], name), joint(frame_b, name))
            self.assertLessEqual(from_a, 1.25 * (1 - beta) * mismatch + fit, name)
            self.assertLessEqual(from_b, 1.25 * beta * mismatch + fit, name)
            worst_a = max(worst_a, from_a)
        # A blend indeed (this window's mismatch is several units), not frame A itself.
        self.assertGreater(worst_a, 1.0)

    def amc_frame(self, number):
        """{bone: [values]} of the frame labelled `number` (the synthetic file starts at 1)."""
        with open(self.amc) as f:
            lines = f.read().splitlines()
        start = lines.index(str(number)) + 1
        frame = {}
        for line in lines[start:]:
            fields = line.split()
            if len(fields) == 1 and fields[0].isdigit():
                break
            frame[fields[0]] = [float(v) for v in fields[1:]]
        return frame

    def dof_values(self, mode_args, times):
        result = run("sample", self.asf, self.amc, *mode_args, "--kind", "dof_values",
                     "--times", ",".join(repr(t) for t in times), "--json")
        sampled = self.json_of(result)
        self.assertEqual(list(sampled), ["channels", "samples"])
        channels, _ = self.skeleton_channels(self.asf, self.amc)
        self.assertEqual(sampled["channels"], [f"{bone}.{dof}" for bone, dof in channels])
        self.assertEqual([s["time"] for s in sampled["samples"]], times)
        return sampled["channels"], [s["values"] for s in sampled["samples"]]

    def test_sample_dof_values_raw_are_the_amc_frames(self):
        names, values = self.dof_values(["--mode", "raw"], [0.0, 17 / 120])
        for frame_values, label in zip(values, (1, 18)):
            frame = self.amc_frame(label)
            by_bone = {}
            for name, value in zip(names, frame_values):
                by_bone.setdefault(name.split(".")[0], []).append(value)
            self.assertEqual(set(by_bone), set(frame))
            for bone, expected in frame.items():
                for got, want in zip(by_bone[bone], expected):
                    self.assertAlmostEqual(got, want, delta=1e-9, msg=f"frame {label} {bone}")

    def test_sample_dof_values_loop_repeat_and_the_root_travels(self):
        report = self.check_loop(self.asf, self.amc, "auto")
        period = report["period_s"]
        names, values = self.dof_values(["--mode", "loop", "--loop", "auto"],
                                        [0.0, period, 10 * period, 0.3 * period])
        index = {name: i for i, name in enumerate(names)}
        start = values[0]
        for k, later in ((1, values[1]), (10, values[2])):
            # Every non-root channel repeats each cycle...
            for name, i in index.items():
                if not name.startswith("root."):
                    self.assertAlmostEqual(later[i], start[i], delta=1e-6, msg=f"{name} cycle {k}")
            # ... the root's translation advances by the stride, turned by the yaw per cycle
            # after each cycle, and its height repeats; ry turns by the yaw per cycle.
            yaw = math.radians(report["yaw_per_cycle_deg"])
            sx, _, sz = report["stride"]
            expected = [0.0, 0.0, 0.0]
            for m in range(k):
                expected[0] += sx * math.cos(m * yaw) + sz * math.sin(m * yaw)
                expected[2] += -sx * math.sin(m * yaw) + sz * math.cos(m * yaw)
            for axis, dof in enumerate(("tx", "ty", "tz")):
                self.assertAlmostEqual(later[index["root." + dof]] - start[index["root." + dof]],
                                       expected[axis], delta=1e-6 * k, msg=f"{dof} cycle {k}")
            self.assertAlmostEqual(later[index["root.ry"]] - start[index["root.ry"]],
                                   k * report["yaw_per_cycle_deg"], delta=0.5)
        # Mid-cycle is a different pose.
        self.assertGreater(max(abs(a - b) for a, b in zip(values[3], start)), 1.0)

    def test_sample_dof_values_bad_input(self):
        base = ["sample", self.asf, self.amc, "--times", "0"]
        self.assert_bad_input(run(*base, "--kind", "world"), "--kind")
        self.assert_bad_input(run(*base, "--kind", "dof_values", "--levels", "0-1"), "--kind")
        self.assert_bad_input(run(*base, "--mode", "loop", "--loop", "0:5", "--kind",
                                  "dof_values"), "5")

    def test_fit_bad_input(self):
        for tolerance in ("0", "-1", "nan", "inf"):
            with self.subTest(tolerance=tolerance):
                self.assert_bad_input(run("fit", self.asf, self.amc, "--tolerance", tolerance,
                                          "--json"), "tolerance")
        self.assert_bad_input(run("fit", self.asf, self.amc), "--tolerance")
        self.assert_bad_input(run("fit", self.asf, self.one_frame, "--tolerance", "0.01"),
                              "one_frame.amc", "frame")
        self.assert_bad_input(run("fit", self.asf, self.amc, "--tolerance", "0.01", "--fps", "0"),
                              "--fps")

    def test_loop_bad_input(self):
        cases = [
            ("0:9999", ["9999"]),     # outside the clip
            ("0:5", ["0", "5"]),      # shorter than the minimum cycle
            ("100:20", ["100"]),      # reversed
            ("abc", ["--loop", "abc"]),
            ("1:2:3", ["--loop"]),
            ("-1:20", ["--loop"]),
            ("", ["--loop"]),
        ]
        for window, fragments in cases:
            with self.subTest(window=window):
                self.assert_bad_input(run("loop", self.asf, self.amc, "--loop", window, "--json"),
                                      *fragments)
        self.assert_bad_input(run("loop", self.asf, self.amc), "--loop")
        self.assert_bad_input(run("loop", self.asf, self.one_frame, "--loop", "auto"),
                              "one_frame.amc")
        self.assert_bad_input(run("loop", self.asf, self.amc, "--loop", "auto", "--tolerance",
                                  "0"), "--tolerance")

    def test_nothing_loopable_names_the_best_score(self):
        result = run("loop", self.asf, self.rising, "--loop", "auto", "--json")
        self.assert_bad_input(result, "rising.amc", "score")
        self.assertEqual(result.stdout, "")

    def test_sample_mode_bad_input(self):
        base = ["sample", self.asf, self.amc]
        cases = [
            (["--mode", "fit", "--times", "0"], "--tolerance"),
            (["--mode", "fit", "--tolerance", "0", "--times", "0"], "tolerance"),
            (["--mode", "loop", "--times", "0"], "--loop"),
            (["--mode", "loop", "--loop", "0:5", "--times", "0"], "5"),
            (["--mode", "loop", "--loop", "auto", "--times", "-0.5"], "-0.5"),
            (["--mode", "loop", "--loop", "auto", "--times", "0,inf"], "--times"),
            (["--mode", "raw", "--loop", "auto", "--times", "0"], "--loop"),
            (["--mode", "raw", "--tolerance", "0.01", "--times", "0"], "--tolerance"),
            (["--mode", "fit", "--tolerance", "0.01", "--loop", "auto", "--times", "0"], "--loop"),
        ]
        for extra, fragment in cases:
            with self.subTest(args=extra):
                self.assert_bad_input(run(*base, *extra), fragment)

    def test_plot_writes_csvs_and_pngs(self):
        self.check_plot(self.asf, self.amc, "--cycles", "5", "--channels",
                        "root.ty,lfemur.rx, ltibia.rx")

    def test_plot_without_loop(self):
        self.check_plot(self.asf, self.amc, "--loop", "none", expect_loop=False)

    def test_plot_without_gnuplot_writes_csvs_and_says_how(self):
        with tempfile.TemporaryDirectory() as empty_path, tempfile.TemporaryDirectory() as out:
            env = dict(os.environ, PATH=empty_path)
            result = run("plot", self.asf, self.amc, "--out", out, "--cycles", "2", env=env)
            self.assert_ok(result)
            self.assertIn("gnuplot not found", result.stdout)
            self.assertIn("gnuplot plots.gnuplot", result.stdout)
            files = set(os.listdir(out))
            self.assertTrue({"fit.csv", "fit_channels.csv", "loop.csv", "loop_seam.csv",
                             "plots.gnuplot"} <= files)
            self.assertFalse(any(name.endswith(".png") for name in files))
            header, rows = read_csv(os.path.join(out, "loop.csv"))
            report = self.check_loop(self.asf, self.amc, "auto")
            self.assertEqual(len(rows), math.floor(2 * report["period_s"] * 120 + 1e-9) + 1)

    def test_plot_bad_input(self):
        with tempfile.TemporaryDirectory() as out:
            base = ["plot", self.asf, self.amc, "--out", out]
            cases = [
                (["--channels", "lfemur.rq"], "lfemur.rq"),
                (["--channels", "nosuchbone.rx"], "nosuchbone.rx"),
                (["--cycles", "0"], "--cycles"),
                (["--tolerance", "-1"], "tolerance"),
                (["--loop", "0:5"], "5"),
                (["--loop", "sometimes"], "--loop"),
            ]
            for extra, fragment in cases:
                with self.subTest(args=extra):
                    self.assert_bad_input(run(*base, *extra), fragment)
            self.assert_bad_input(run("plot", self.asf, self.amc), "--out")
            self.assert_bad_input(run("plot", self.asf, self.amc, "--out", self.asf), "--out")


class SharedData(FitLoopTestCase):
    def setUp(self):
        if not have_data():
            self.skipTest(f"shared test data not found at {DATA}; skipping")
        self.asf = mocap_file("cmu_09/09-run.asf")
        self.amc = mocap_file("cmu_09/09_06-run.amc")

    def test_fit_09_06_run(self):
        report = self.check_fit(self.asf, self.amc, 0.01)
        self.assertEqual(report["raw_values"], 141 * 62)

    def test_sample_fit_09_06_within_tolerance_of_fk(self):
        self.check_fit_samples_near_fk(self.asf, self.amc, 0.01, [0, 1, 33, 70, 139, 140])

    def test_loop_09_06_run(self):
        report = self.check_loop(self.asf, self.amc, "auto")
        self.assertGreater(report["stride"][2], 30.0)  # a run of about 2.7 m per cycle
        self.assertGreater(report["period_s"], 0.5)
        self.assertLess(report["period_s"], 1.0)
        for key in SEAM_KEYS[1:]:
            self.assertLess(report["seam"][key], report["seam_naive_cut"][key] / 2)
        self.check_loop_travels(self.asf, self.amc, "auto", report)

    def test_kicks_loop_through_a_synthesised_transition(self):
        # No recorded window holding the kick closes: auto synthesises a transition from the
        # stance after the kick back to the one before it (docs/looping.md).
        asf = mocap_file("cmu_10/10.asf")
        for amc, action in (("10_01.amc", [537, 723]), ("10_03.amc", [22, 229])):
            with self.subTest(amc=amc):
                result = run("loop", asf, mocap_file("cmu_10/" + amc), "--loop", "auto",
                             "--json")
                self.assert_ok(result)
                report = json.loads(result.stdout)
                self.assertEqual(report["action"], action)
                self.assertLessEqual(report["start_frame"], action[0])
                self.assertGreaterEqual(report["end_frame"], action[1])
                self.assertLessEqual(report["seam_ratio"], 1.0)
                transition = report["transition"]
                self.assertEqual(transition["kept"], [report["start_frame"], report["end_frame"]])
                self.assertGreater(transition["seconds"], 0.5)
                self.assertLess(transition["pivot_slide"], 0.45 / 25.4)  # 1 mm
                self.assertIn("synthesised transition", result.stderr)

    def test_kick_10_01_auto_any_loops_the_stance_and_says_where_the_action_is(self):
        asf, amc = mocap_file("cmu_10/10.asf"), mocap_file("cmu_10/10_01.amc")
        report = self.check_loop(asf, amc, "auto-any")
        self.assertIsNone(report["action"])
        self.assertIsNone(report["transition"])
        self.assertLess(report["end_frame"], 537)
        explicit = run("loop", asf, amc, "--loop", "39:101", "--json")
        self.assert_ok(explicit)
        self.assertEqual(json.loads(explicit.stdout)["action"], [537, 723])
        self.assertIn("does not hold all of the action", explicit.stderr)

    def test_plot_09_06_and_10_01(self):
        self.check_plot(self.asf, self.amc, "--tolerance", "0.01")
        # auto refuses the kick (no window holding it closes); auto-any loops the stance.
        self.check_plot(mocap_file("cmu_10/10.asf"), mocap_file("cmu_10/10_01.amc"),
                        "--cycles", "4", "--loop", "auto-any")


if __name__ == "__main__":
    sys.exit(main(SyntheticData, SharedData))
