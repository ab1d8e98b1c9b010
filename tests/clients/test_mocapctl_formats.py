"""`mocapctl query|stream --format json|csv` against a real mocapd, read back with Python's json
and csv modules: every pose's fields as docs/clients.md names them, the values equal to what the
Python client (clients/python, an independent decoder) gets for the same query, and stdout
holding nothing but the records.

    test_mocapctl_formats.py --mocapd PATH --mocapctl PATH --mocap PATH --python-client DIR
"""

import argparse
import csv
import io
import json
import math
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
import mocap_client  # noqa: E402  (clients/python, stdlib only)
from tests.daemon import Daemon  # noqa: E402  (clients/python/tests/daemon.py)

# The names SPEC 4.2's value order gets in --format json|csv (docs/clients.md).
KIND_FIELDS = {
    "local_quaternions": ["qx", "qy", "qz", "qw"],
    "world_transforms": ["qx", "qy", "qz", "qw", "x", "y", "z"],
    "world_tips": ["x", "y", "z"],
}
STREAM_COLUMNS = ["clip", "seq", "server_time_ns", "clip_time", "dropped", "age_us"]


def fields_of(kind, bone, velocities):
    # The Python client names dofs itself (SPEC 4.1 codes to rx .. l).
    names = list(bone["dofs"]) if kind == "dof_values" else list(KIND_FIELDS[kind])
    return names + [name + "_rate" for name in names] if velocities else names


class Formats(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.data = tempfile.TemporaryDirectory(prefix="mocapctl-formats-")
        synth = subprocess.run([ARGS.mocap, "synth", "--out", cls.data.name, "--seconds", "2"],
                               capture_output=True, text=True)
        if synth.returncode != 0:
            raise RuntimeError(f"mocap synth failed: {synth.stderr}")
        files = f"{cls.data.name}/synth.asf:{cls.data.name}/synth_run.amc"
        # A name CSV must quote (comma and quotes) and JSON must escape.
        cls.odd_name = 'run, "fast"'
        cls.daemon = Daemon("--clip", f"demo={files}", "--clip", f"{cls.odd_name}={files}")
        cls.client = mocap_client.Client(cls.daemon.address, client_name="formats-test")
        cls.skeleton = cls.client.get_skeleton("demo")

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.daemon.stop()
        cls.data.cleanup()

    def ctl(self, *args, expect=0):
        result = subprocess.run([ARGS.mocapctl, "--server", self.daemon.address, *map(str, args)],
                                capture_output=True, text=True, timeout=60)
        self.assertEqual(result.returncode, expect, f"stdout:\n{result.stdout[-1500:]}\n"
                                                    f"stderr:\n{result.stderr[-1500:]}")
        return result

    def bone_names(self, bones):
        return [self.skeleton["bones"][b]["name"] for b in bones]

    def reference(self, times, kind, velocities=False, bones=()):
        """The Python client's answer to the same QUERY, as {bone: {field: value}} per time."""
        poses = self.client.query("demo", times, mode="raw", kind=kind, velocities=velocities,
                                  bones=list(bones))
        layout = poses["layout"]
        per_pose = sum(layout["values_per_bone"])
        out = []
        for t in range(len(times)):
            values = poses["values"][t * per_pose:(t + 1) * per_pose]
            pose, next_value = {}, 0
            for b, count in zip(layout["bones"], layout["values_per_bone"]):
                bone = self.skeleton["bones"][b]
                fields = fields_of(kind, bone, velocities)
                self.assertEqual(len(fields), count, bone["name"])
                pose[bone["name"]] = dict(zip(fields, values[next_value:next_value + count]))
                next_value += count
            out.append(pose)
        return poses["clip_times"], out

    # ------------------------------------------------------------------ query

    def test_query_json_is_one_object_per_pose_with_the_clients_values(self):
        times = [0.0, 0.25, 1.0 / 3.0, 1.5]
        for kind in ("dof_values", "local_quaternions", "world_transforms", "world_tips"):
            for velocities in (False, True):
                with self.subTest(kind=kind, velocities=velocities):
                    args = ["query", "demo", "--times", ",".join(map(repr, times)), "--kind", kind,
                            "--format", "json"] + (["--velocities"] if velocities else [])
                    lines = self.ctl(*args).stdout.splitlines()
                    self.assertEqual(len(lines), len(times))
                    clip_times, expected = self.reference(times, kind, velocities)
                    for line, time, clip_time, pose in zip(lines, times, clip_times, expected):
                        record = json.loads(line)
                        self.assertEqual(list(record), ["clip", "time", "clip_time", "bones"])
                        self.assertEqual(record["clip"], "demo")
                        self.assertEqual(record["time"], time)
                        self.assertEqual(record["clip_time"], clip_time)
                        self.assertEqual(list(record["bones"]),
                                         self.bone_names(range(len(self.skeleton["bones"]))))
                        self.assertEqual(record["bones"], pose)  # exact: shortest round trip

    def test_query_csv_has_a_header_then_one_row_per_pose(self):
        times = [0.0, 0.5, 1.25]
        bones = [0, 2, 5]
        names = ",".join(self.bone_names(bones))
        text = self.ctl("query", "demo", "--times", ",".join(map(str, times)), "--bones", names,
                        "--kind", "dof_values", "--velocities", "--format", "csv").stdout
        rows = list(csv.reader(io.StringIO(text, newline="")))
        header = rows[0]
        expected_header = ["clip", "time", "clip_time"] + [
            f"{self.skeleton['bones'][b]['name']}.{field}" for b in bones
            for field in fields_of("dof_values", self.skeleton["bones"][b], True)]
        self.assertEqual(header, expected_header)
        self.assertEqual(len(rows), 1 + len(times))
        clip_times, expected = self.reference(times, "dof_values", True, bones)
        for row, time, clip_time, pose in zip(rows[1:], times, clip_times, expected):
            self.assertEqual(len(row), len(header))
            self.assertEqual(row[0], "demo")
            self.assertEqual(float(row[1]), time)
            self.assertEqual(float(row[2]), clip_time)
            for column, cell in zip(header[3:], row[3:]):
                bone, field = column.split(".")
                self.assertEqual(float(cell), pose[bone][field], column)

    def test_query_text_stays_the_default(self):
        default = self.ctl("query", "demo", "--times", "0.5", "--bones", "0").stdout
        self.assertEqual(default, self.ctl("query", "demo", "--times", "0.5", "--bones", "0",
                                           "--format", "text").stdout)
        self.assertTrue(default.startswith("time 0.5 (sampled 0.5)\n  root "), default)

    def test_clip_names_are_quoted_and_escaped(self):
        record = json.loads(self.ctl("query", self.odd_name, "--times", "0", "--bones", "0",
                                     "--format", "json").stdout)
        self.assertEqual(record["clip"], self.odd_name)
        rows = list(csv.reader(io.StringIO(self.ctl("query", self.odd_name, "--times", "0",
                                                    "--bones", "0", "--format", "csv").stdout,
                                           newline="")))
        self.assertEqual(rows[0], ["clip", "time", "clip_time", "root.x", "root.y", "root.z"])
        self.assertEqual(rows[1][0], self.odd_name)

    def test_bad_format_and_json_with_format_are_usage_errors(self):
        self.assertIn("--format", self.ctl("query", "demo", "--times", "0", "--format", "xml",
                                           expect=2).stderr)
        self.assertIn("--format", self.ctl("stream", "demo", "--format", "yaml",
                                           expect=2).stderr)
        self.assertIn("excludes", self.ctl("query", "demo", "--times", "0", "--json", "--format",
                                           "csv", expect=2).stderr)

    # ----------------------------------------------------------------- stream

    def stream(self, *args):
        result = self.ctl("stream", "demo", "--rate", "60", "--seconds", "0.5", *args)
        self.assertRegex(result.stderr, r"subscribed \d+ at 60(\.0)? Hz")
        self.assertRegex(result.stderr, r"received \d+, server sent \d+")
        return result.stdout

    def check_frames(self, frames, bones, kind):
        self.assertGreaterEqual(len(frames), 5, "half a second at 60 Hz")
        sequences = [frame["seq"] for frame in frames]
        self.assertEqual(sequences, sorted(set(sequences)))
        for frame in frames:
            self.assertEqual(frame["clip"], "demo")
            self.assertGreaterEqual(frame["clip_time"], 0.0)
            self.assertGreater(frame["server_time_ns"], 0)
            self.assertGreaterEqual(frame["age_us"], 0.0)  # mocapd offers `time`: clocks synced
            self.assertEqual(list(frame["bones"]), self.bone_names(bones))
            for b in bones:
                fields = frame["bones"][self.skeleton["bones"][b]["name"]]
                self.assertEqual(list(fields), fields_of(kind, self.skeleton["bones"][b], False))
        # A frame's values are the pose at its clip time: the same QUERY gives the same numbers
        # (a raw stream samples exactly like QUERY, SPEC 5.11).
        last = frames[-1]
        _, (pose,) = self.reference([last["clip_time"]], kind, False, bones)
        for name, fields in pose.items():
            for field, value in fields.items():
                self.assertTrue(math.isclose(last["bones"][name][field], value, rel_tol=1e-9,
                                             abs_tol=1e-9), f"{name}.{field}")

    def test_stream_json_is_one_object_per_frame_and_nothing_else(self):
        text = self.stream("--bones", "0,3", "--kind", "world_transforms", "--format", "json")
        frames = [json.loads(line) for line in text.splitlines()]
        for frame in frames:
            self.assertEqual(list(frame), STREAM_COLUMNS + ["bones"])
            self.assertIsInstance(frame["seq"], int)
            self.assertIsInstance(frame["dropped"], int)
        self.check_frames(frames, [0, 3], "world_transforms")

    def test_stream_csv_has_a_header_then_one_row_per_frame(self):
        bones = [1, 2]
        text = self.stream("--bones", "1,2", "--kind", "dof_values", "--format", "csv")
        rows = list(csv.DictReader(io.StringIO(text, newline="")))
        header = text.splitlines()[0].split(",")
        self.assertEqual(header, STREAM_COLUMNS + [
            f"{self.skeleton['bones'][b]['name']}.{field}" for b in bones
            for field in fields_of("dof_values", self.skeleton["bones"][b], False)])
        frames = []
        for row in rows:
            self.assertNotIn(None, row, "a row with more cells than the header")
            frame = {"clip": row["clip"], "seq": int(row["seq"]),
                     "server_time_ns": int(row["server_time_ns"]),
                     "clip_time": float(row["clip_time"]), "dropped": int(row["dropped"]),
                     "age_us": float(row["age_us"]),
                     # A bone without values (lhipjoint has no dofs) has no column.
                     "bones": {name: {} for name in self.bone_names(bones)}}
            for column in header[len(STREAM_COLUMNS):]:
                bone, field = column.split(".")
                frame["bones"][bone][field] = float(row[column])
            frames.append(frame)
        self.check_frames(frames, bones, "dof_values")


if __name__ == "__main__":
    sys.argv = sys.argv[:1]
    unittest.main(verbosity=2)
