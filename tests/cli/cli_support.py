"""Shared by the `mocap` contract tests (tests/cli/test_*.py): the command line every script
takes, running the binary, the checks on exit codes and JSON spelling, pose distances, and the
exit status CTest reads (77: everything skipped).

Each script is run as `SCRIPT --mocap PATH [--data DIR] [--group synthetic|shared_data|all]`; the
command line is read when this module is first imported, so MOCAP and DATA are plain constants.
MOCAP_SHARED_DATA_DIR in the environment overrides --data.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import unittest


def _command_line():
    parser = argparse.ArgumentParser(description=sys.modules["__main__"].__doc__)
    parser.add_argument("--mocap", required=True, help="path of the mocap binary")
    parser.add_argument("--data", default=None, help="shared data directory")
    parser.add_argument("--group", choices=["synthetic", "shared_data", "all"], default="all")
    args, _ = parser.parse_known_args()
    data = os.environ.get("MOCAP_SHARED_DATA_DIR") or args.data
    return os.path.abspath(args.mocap), os.path.abspath(data) if data else None, args.group


MOCAP, DATA, GROUP = _command_line()


def run(*args, timeout=300, env=None):
    """`mocap ARGS...` with captured text output."""
    return subprocess.run([MOCAP, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env)


def have_data():
    return DATA is not None and os.path.isdir(os.path.join(DATA, "mocap"))


def mocap_file(relative):
    return os.path.join(DATA, "mocap", relative)


def distance(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


def max_joint_distance(a, b):
    """Largest Euclidean distance over the root and every tip of two {"root", "tips"} poses."""
    worst = distance(a["root"], b["root"])
    for bone, tip in b["tips"].items():
        worst = max(worst, distance(a["tips"][bone], tip))
    return worst


class CliTestCase(unittest.TestCase):
    def assert_ok(self, result):
        self.assertEqual(result.returncode, 0,
                         f"stdout:\n{result.stdout[-2000:]}\nstderr:\n{result.stderr[-2000:]}")

    def assert_bad_input(self, result, *fragments):
        """Exit 2 with a message on stderr that names every fragment."""
        self.assertEqual(result.returncode, 2, f"expected exit 2; stdout:\n{result.stdout[-500:]}"
                         f"\nstderr:\n{result.stderr}")
        self.assertNotEqual(result.stderr.strip(), "", "error message missing on stderr")
        for fragment in fragments:
            self.assertIn(fragment, result.stderr)

    def assert_python_json_format(self, text):
        """Output must be byte-identical to Python's json.dumps of its own parse."""
        stripped = text.rstrip("\n")
        self.assertEqual(json.dumps(json.loads(stripped)), stripped, "not Python json.dumps form")


def main(synthetic, shared_data):
    """Runs the test case classes GROUP selects; returns the process exit status."""
    loader = unittest.TestLoader()
    suite = unittest.TestSuite()
    if GROUP in ("synthetic", "all"):
        suite.addTests(loader.loadTestsFromTestCase(synthetic))
    if GROUP in ("shared_data", "all"):
        suite.addTests(loader.loadTestsFromTestCase(shared_data))
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    if not result.wasSuccessful():
        return 1
    if result.testsRun > 0 and len(result.skipped) == result.testsRun:
        return 77  # everything skipped: let CTest report it as skipped
    return 0
