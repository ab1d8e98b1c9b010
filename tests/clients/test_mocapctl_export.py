"""`mocapctl export` against a real mocapd, compared with `mocap export` of the same clip from
its files with the same options: BVH and CSV files identical byte for byte, AMC files identical
but for their first comment (which names the program and the source) and ASF files identical
but for what SKELETON does not carry (`:version`, `:documentation`). Covers the embedded demo
clip, a clip from `mocap synth` files and a BVH clip (its root renamed, names with spaces), in
raw, fit, loop (cycles, seconds, enough frames for several QUERY batches) and at another rate;
and bad input: an unknown clip, loop mode on a clip without a loop, --cycles outside loop mode,
a name ASF cannot hold.

    test_mocapctl_export.py --mocapd PATH --mocapctl PATH --mocap PATH --python-client DIR
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import unittest


def command_line():
    parser = argparse.ArgumentParser(description=__doc__)
    for name in ("--mocapd", "--mocapctl", "--mocap", "--python-client"):
        parser.add_argument(name, required=True)
    return parser.parse_args()


ARGS = command_line()
os.environ["MOCAPD"] = ARGS.mocapd
sys.path.insert(0, ARGS.python_client)
from tests.daemon import Daemon  # noqa: E402  (clients/python/tests/daemon.py)

FIT_TOLERANCE = 0.01  # the [[clip]] fit_tolerance default mocapd fits with

# The same option sets for both programs.
OPTION_SETS = {
    "raw": [],
    "fit": ["--mode", "fit"],
    "loop2": ["--mode", "loop", "--cycles", "2"],
    "rate30": ["--rate", "30"],
    "loop_seconds": ["--mode", "loop", "--seconds", "1.7", "--rate", "47"],
}
# 180 s of loop at 120 Hz: 21601 frames, several pipelined QUERY batches.
LONG_LOOP = ["--mode", "loop", "--seconds", "180"]

# Root "Hips" (ASF calls it "root"), a joint name with spaces (BVH holds it, ASF cannot).
SPACED_BVH = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\tJOINT Left Upper Arm
\t{
\t\tOFFSET 1 2 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -3 0
\t\t}
\t}
}
MOTION
Frames: 4
Frame Time: 0.04
0 1 0 0 0 0 10 20 30
0.5 1.1 0 5 -3 2 15 25 -35
1 1.2 0.1 10 -6 4 20 30 -40
1.5 1.1 0.2 15 -9 6 25 35 -45
"""


def run(program, *args):
    return subprocess.run([program, *map(str, args)], capture_output=True, text=True, timeout=120)


def without_first_line(text):
    return text.split("\n", 1)[1]


def without_unsent_asf_fields(text):
    """ASF text without its :version line and :documentation block."""
    kept, in_documentation = [], False
    for line in text.split("\n"):
        if line.startswith(":"):
            in_documentation = line.startswith(":documentation")
            if in_documentation or line.startswith(":version"):
                continue
        if not in_documentation:
            kept.append(line)
    return "\n".join(kept)


class MocapctlExport(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="mocapctl-export-")
        # The demo clip of a mocapd without clips; its frames are `mocap synth`'s run of the same
        # frame count, the files `mocap export` reads for it.
        cls.demo_daemon = Daemon()
        listed = json.loads(cls.ctl_at(cls.demo_daemon, "list", "--json").stdout)
        demo = next(clip for clip in listed if clip["name"] == "demo")
        cls.demo_files = cls.synth("demo", demo["frame_count"] / demo["fps"])

        # A clip from synth files, the same files without a loop, and a BVH clip.
        cls.run_files = cls.synth("run", 3.0)
        cls.spaced_bvh = os.path.join(cls.tmp.name, "spaced.bvh")
        with open(cls.spaced_bvh, "w") as f:
            f.write(SPACED_BVH)
        config = os.path.join(cls.tmp.name, "clips.toml")
        with open(config, "w") as f:
            for name, extra in (("run", ""), ("still", 'loop = "off"\n')):
                f.write(f'[[clip]]\nname = "{name}"\nskeleton = "{cls.run_files[0]}"\n'
                        f'motion = "{cls.run_files[1]}"\n{extra}\n')
            f.write(f'[[clip]]\nname = "spaced"\nmotion = "{cls.spaced_bvh}"\n')
        cls.files_daemon = Daemon("--config", config)

    @classmethod
    def tearDownClass(cls):
        cls.demo_daemon.stop()
        cls.files_daemon.stop()
        cls.tmp.cleanup()

    @classmethod
    def synth(cls, name, seconds):
        out = os.path.join(cls.tmp.name, name)
        result = run(ARGS.mocap, "synth", "--out", out, "--seconds", repr(seconds))
        if result.returncode != 0:
            raise RuntimeError(f"mocap synth failed: {result.stderr}")
        return [os.path.join(out, "synth.asf"), os.path.join(out, "synth_run.amc")]

    @staticmethod
    def ctl_at(daemon, *args):
        return run(ARGS.mocapctl, "--server", daemon.address, *args)

    def path(self, name):
        return os.path.join(self.tmp.name, name)

    def assert_ok(self, result, what):
        self.assertEqual(result.returncode, 0, f"{what}: stdout:\n{result.stdout[-1500:]}\n"
                                               f"stderr:\n{result.stderr[-1500:]}")

    def assert_bad_input(self, result, *fragments):
        self.assertEqual(result.returncode, 2, f"expected exit 2; stdout:\n{result.stdout}\n"
                                               f"stderr:\n{result.stderr}")
        for fragment in fragments:
            self.assertIn(fragment, result.stderr)

    def export_both(self, daemon, clip, sources, options, extension, name):
        """Exports `clip` with mocapctl and its `sources` with mocap; returns the two paths."""
        ctl_out, cli_out = self.path(f"{name}.ctl.{extension}"), self.path(f"{name}.cli.{extension}")
        what = f"{clip} {' '.join(options)} {extension}"
        result = self.ctl_at(daemon, "export", clip, *options, "--out", ctl_out)
        self.assert_ok(result, "mocapctl " + what)
        self.assertTrue(result.stdout.startswith(f"wrote {ctl_out}"), result.stdout)
        tolerance = ["--tolerance", FIT_TOLERANCE] if "fit" in options else []
        self.assert_ok(run(ARGS.mocap, "export", *sources, *options, *tolerance, "--quiet",
                           "--out", cli_out), "mocap " + what)
        return ctl_out, cli_out

    def assert_same_files(self, daemon, clip, sources, options, name):
        for extension in ("bvh", "csv"):
            with self.subTest(clip=clip, options=options, format=extension):
                ctl_out, cli_out = self.export_both(daemon, clip, sources, options, extension, name)
                with open(ctl_out, "rb") as a, open(cli_out, "rb") as b:
                    self.assertTrue(a.read() == b.read(), f"{ctl_out} differs from {cli_out}")
        with self.subTest(clip=clip, options=options, format="amc"):
            ctl_out, cli_out = self.export_both(daemon, clip, sources, options, "amc", name)
            with open(ctl_out) as a, open(cli_out) as b:
                ctl_amc, cli_amc = a.read(), b.read()
            mode = options[options.index("--mode") + 1] if "--mode" in options else "raw"
            self.assertTrue(ctl_amc.startswith(
                f'#exported by mocapctl export: {mode} mode of clip "{clip}" on {daemon.address}, '),
                ctl_amc.split("\n", 1)[0])
            self.assertTrue(cli_amc.startswith(f"#exported by mocap export: {mode} mode of "))
            self.assertTrue(without_first_line(ctl_amc) == without_first_line(cli_amc),
                            f"{ctl_out} differs from {cli_out} after the comment")
            with open(ctl_out[:-4] + ".asf") as a, open(cli_out[:-4] + ".asf") as b:
                ctl_asf, cli_asf = a.read(), b.read()
            self.assertNotIn(":version", ctl_asf)
            self.assertEqual(without_unsent_asf_fields(ctl_asf), without_unsent_asf_fields(cli_asf))

    def test_demo_clip_files_are_those_of_mocap_export(self):
        for name, options in OPTION_SETS.items():
            self.assert_same_files(self.demo_daemon, "demo", self.demo_files, options,
                                   f"demo_{name}")

    def test_synth_clip_files_are_those_of_mocap_export(self):
        for name, options in OPTION_SETS.items():
            self.assert_same_files(self.files_daemon, "run", self.run_files, options,
                                   f"run_{name}")

    def test_a_long_loop_comes_in_several_batches_and_is_the_same(self):
        ctl_out, cli_out = self.export_both(self.files_daemon, "run", self.run_files, LONG_LOOP,
                                            "bvh", "long_loop")
        with open(ctl_out, "rb") as a, open(cli_out, "rb") as b:
            ctl_bvh = a.read()
            self.assertTrue(ctl_bvh == b.read(), f"{ctl_out} differs from {cli_out}")
        self.assertIn(b"Frames: 21601\n", ctl_bvh)

    def test_bvh_clip_keeps_its_names_and_amc_refuses_spaced_ones(self):
        for extension in ("bvh", "csv"):
            ctl_out, cli_out = self.export_both(self.files_daemon, "spaced", [self.spaced_bvh],
                                                ["--rate", "50"], extension, "spaced")
            with open(ctl_out, "rb") as a, open(cli_out, "rb") as b:
                self.assertTrue(a.read() == b.read(), f"{ctl_out} differs from {cli_out}")
        with open(self.path("spaced.ctl.bvh")) as f:
            text = f.read()
        self.assertIn("ROOT Hips\n", text)
        self.assertIn("JOINT Left Upper Arm\n", text)
        out = self.path("spaced.amc")
        self.assert_bad_input(self.ctl_at(self.files_daemon, "export", "spaced", "--out", out),
                              'clip "spaced"', "cannot write ASF/AMC", "Left Upper Arm")
        self.assertFalse(os.path.exists(out))

    def test_bad_input(self):
        out = self.path("bad.bvh")
        self.assert_bad_input(self.ctl_at(self.files_daemon, "export", "nosuch", "--out", out),
                              'no clip "nosuch"', "run", "still")
        self.assert_bad_input(self.ctl_at(self.files_daemon, "export", "still", "--mode", "loop",
                                          "--out", out), 'clip "still" has no loop')
        self.assert_bad_input(self.ctl_at(self.files_daemon, "export", "run", "--cycles", "2",
                                          "--out", out), "--cycles", "--mode loop")
        self.assert_bad_input(self.ctl_at(self.files_daemon, "export", "run", "--mode", "loop",
                                          "--cycles", "0", "--out", out), "--cycles", "got 0")
        self.assert_bad_input(self.ctl_at(self.files_daemon, "export", "run", "--out-asf",
                                          self.path("bad.asf"), "--out", out), "--out-asf")
        self.assert_bad_input(self.ctl_at(self.files_daemon, "export", "run", "--out",
                                          self.path("bad.txt")), "--format", ".bvh")
        self.assert_bad_input(self.ctl_at(self.files_daemon, "export", "run", "--mode", "loop",
                                          "--seconds", "1e6", "--out", out), "poses")
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    sys.argv = sys.argv[:1]
    unittest.main(verbosity=2)
