#!/usr/bin/env python3
"""`mocap-conformance --junit FILE` against a real mocapd, the report read back with
xml.etree: a testcase for every case the run printed, in its order, each with a time and the
outcome the text line gave (failure and skipped elements carrying the reason), suite counts that
add up; only the cases --case picks; every case failed against an address nobody listens on; and
a usage error (exit 2) for a report that cannot be written, before any case runs.

    test_junit_report.py --mocapd PATH --suite PATH
"""

import argparse
import pathlib
import re
import socket
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ElementTree

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from run_conformance import TOKEN, start_mocapd  # noqa: E402


def command_line():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--mocapd", required=True)
    parser.add_argument("--suite", required=True)
    return parser.parse_args()


ARGS = command_line()
LINE = re.compile(r"^(PASS|FAIL|SKIP) ([a-z0-9_]+)(?:: (.*))?$")


def printed_outcomes(stdout):
    """[(name, outcome, reason)] from the suite's text output, in order."""
    outcomes = []
    for line in stdout.splitlines():
        match = LINE.match(line)
        if match:
            outcomes.append((match.group(2), match.group(1), match.group(3) or ""))
    return outcomes


def all_case_names():
    listed = subprocess.run([ARGS.suite, "--list"], capture_output=True, text=True, check=True)
    return [line.split()[0] for line in listed.stdout.splitlines() if line.strip()]


def unused_tcp_address():
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"127.0.0.1:{probe.getsockname()[1]}"  # closed again: nobody listens there


class JunitReport(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.TemporaryDirectory(prefix="mocap-junit-")
        cls.directory = pathlib.Path(cls.work.name)
        (cls.directory / "mocapd").mkdir()
        cls.process, cls.log, endpoints = start_mocapd(ARGS.mocapd, cls.directory / "mocapd")
        cls.address = next(e for e in endpoints if not e.startswith("unix:"))

    @classmethod
    def tearDownClass(cls):
        cls.process.terminate()
        cls.process.wait(timeout=30)
        cls.log.close()
        cls.work.cleanup()

    def run_suite(self, report, *args, address=None):
        command = [ARGS.suite, "--junit", str(report), *args, address or self.address]
        return subprocess.run(command, capture_output=True, text=True, timeout=600)

    def check_report(self, report, result):
        """The report must say what the text output said, case by case; returns its cases."""
        root = ElementTree.parse(report).getroot()
        self.assertEqual(root.tag, "testsuites")
        suites = root.findall("testsuite")
        self.assertEqual(len(suites), 1)
        suite = suites[0]
        cases = suite.findall("testcase")
        printed = printed_outcomes(result.stdout)
        self.assertEqual([case.get("name") for case in cases], [name for name, _, _ in printed])

        failures = skipped = 0
        total_time = 0.0
        for case, (name, outcome, reason) in zip(cases, printed):
            with self.subTest(case=name):
                self.assertEqual(case.get("classname"), "mocap-conformance")
                seconds = float(case.get("time"))
                self.assertGreaterEqual(seconds, 0.0)
                total_time += seconds
                failure, skip = case.find("failure"), case.find("skipped")
                if outcome == "PASS":
                    self.assertEqual(len(case), 0, "a passed case has no children")
                elif outcome == "FAIL":
                    failures += 1
                    self.assertIsNotNone(failure)
                    self.assertIsNone(skip)
                    self.assertEqual(failure.get("message"), reason)
                    self.assertEqual(failure.text, reason)
                else:
                    skipped += 1
                    self.assertIsNotNone(skip)
                    self.assertIsNone(failure)
                    self.assertEqual(skip.get("message"), reason)
        for element in (root, suite):
            self.assertEqual(int(element.get("tests")), len(cases))
            self.assertEqual(int(element.get("failures")), failures)
            self.assertEqual(int(element.get("skipped")), skipped)
            self.assertEqual(int(element.get("errors")), 0)
            # Each case's time rounds to a millisecond; the run also spends time between cases.
            self.assertGreaterEqual(float(element.get("time")) + 0.001 * len(cases) + 0.01,
                                    total_time)
        self.assertRegex(suite.get("timestamp"), r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ$")
        server = suite.find("properties/property[@name='server']")
        self.assertIsNotNone(server)
        self.assertEqual(result.returncode, 1 if failures else 0, result.stderr)
        return cases, failures, skipped

    def test_every_case_of_a_full_run_is_in_the_report(self):
        report = self.directory / "full.xml"
        result = self.run_suite(report, "--token", TOKEN)
        cases, _, skipped = self.check_report(report, result)
        self.assertEqual(sorted(case.get("name") for case in cases), sorted(all_case_names()))
        # Without --allow-motion rig_deadman skips (and so do the rig cases on a rig-less mocapd).
        self.assertGreater(skipped, 0)
        self.assertTrue(result.stdout.rstrip().splitlines()[-1].endswith("skipped)"))

    def test_only_the_chosen_cases_are_reported(self):
        report = self.directory / "chosen.xml"
        result = self.run_suite(report, "--case", "pipelining,handshake")
        cases, failures, _ = self.check_report(report, result)
        self.assertEqual(sorted(case.get("name") for case in cases), ["handshake", "pipelining"])
        self.assertEqual(failures, 0)

    def test_cases_against_nobody_are_failures_with_their_reason(self):
        report = self.directory / "unreachable.xml"
        result = self.run_suite(report, "--timeout", "1", "--case", "handshake,pipelining,time_monotonic",
                                address=unused_tcp_address())
        cases, failures, _ = self.check_report(report, result)
        self.assertEqual(len(cases), 3)
        self.assertEqual(failures, 3)
        for case in cases:
            self.assertNotEqual(case.find("failure").get("message"), "")

    def test_a_report_that_cannot_be_written_is_a_usage_error(self):
        report = self.directory / "no-such-directory" / "report.xml"
        result = self.run_suite(report)
        self.assertEqual(result.returncode, 2)
        self.assertIn("--junit", result.stderr)
        self.assertIn(str(report), result.stderr)
        self.assertNotIn("PASS", result.stdout, "no case may run")


if __name__ == "__main__":
    sys.argv = sys.argv[:1]
    unittest.main(verbosity=2)
