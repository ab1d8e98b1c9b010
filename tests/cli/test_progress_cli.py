#!/usr/bin/env python3
"""The progress line of the long `mocap` jobs (retarget, fit, loop --loop auto).

With stderr on a pseudo-terminal each job draws its stages on one line ("loop search: scoring
windows: 137/7140 (1%)"), redrawn with carriage returns, never as wide as the terminal (a wider
line would wrap), and erased before the results; stdout is the same as without a terminal.
With stderr piped, or with --quiet on a terminal, stderr stays empty.

Run: test_progress_cli.py --mocap build/bin/mocap [--data ../shared/data] [--group synthetic|shared_data]
The shared_data group exits 77 (CTest: skipped) when the shared data directory is absent.
"""

import errno
import fcntl
import os
import pty
import struct
import subprocess
import tempfile
import termios

from cli_support import MOCAP, CliTestCase, have_data, main, mocap_file, run

TERMINAL_COLUMNS = 60


def run_on_terminal(*args, columns=TERMINAL_COLUMNS):
    """`mocap ARGS...` with stderr on a pseudo-terminal `columns` wide and stdout piped;
    returns (exit status, stdout, what the terminal received)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, columns, 0, 0))
    with tempfile.TemporaryFile() as stdout:
        process = subprocess.Popen([MOCAP, *map(str, args)], stdout=stdout, stderr=slave,
                                   stdin=subprocess.DEVNULL)
        os.close(slave)
        received = bytearray()
        while True:
            try:
                chunk = os.read(master, 65536)
            except OSError as error:  # EIO: the child closed its end of the terminal
                if error.errno != errno.EIO:
                    raise
                break
            if not chunk:
                break
            received += chunk
        os.close(master)
        status = process.wait(timeout=600)
        stdout.seek(0)
        return status, stdout.read().decode(), received.decode()


class ProgressChecks(CliTestCase):
    def check_job(self, args, stages):
        """The job's progress shows on a terminal (naming every stage in `stages`) and nowhere
        else."""
        status, stdout, terminal = run_on_terminal(*args)
        self.assertEqual(status, 0, terminal)
        for stage in stages:
            self.assertIn(stage, terminal)
        self.assertRegex(terminal, r"\d+/\d+ \(\d+%\)")
        self.assertNotIn("\n", terminal, "progress stays on one line")
        for drawn in terminal.split("\r"):
            self.assertLess(len(drawn), TERMINAL_COLUMNS, f"would wrap: {drawn!r}")
        self.assertEqual(terminal.split("\r")[-1], "", "the line is erased at the end")
        self.assertEqual(terminal.split("\r")[-2].strip(), "", "the line is erased at the end")

        piped = run(*args)
        self.assert_ok(piped)
        self.assertEqual(piped.stderr, "", "no progress when stderr is not a terminal")
        self.assertEqual(piped.stdout, stdout, "progress must not change the results")

        status, quiet_stdout, quiet_terminal = run_on_terminal(*args, "--quiet")
        self.assertEqual(status, 0, quiet_terminal)
        self.assertEqual(quiet_terminal, "", "--quiet draws nothing")
        self.assertEqual(quiet_stdout, stdout)

    def check_help(self, command):
        result = run(command, "--help")
        self.assert_ok(result)
        self.assertIn("--quiet", result.stdout)


class Synthetic(ProgressChecks):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        # Short clips: every stage is drawn as it starts, so a second or two shows them all
        # (the walk holds plants of both feet, the run more than the 0:120 window).
        for kind, seconds in (("run", "2"), ("walk", "1")):
            result = run("synth", "--out", cls.tmp.name, "--kind", kind, "--seconds", seconds)
            assert result.returncode == 0, result.stderr
        cls.asf = os.path.join(cls.tmp.name, "synth.asf")
        cls.run_amc = os.path.join(cls.tmp.name, "synth_run.amc")
        cls.walk_amc = os.path.join(cls.tmp.name, "synth_walk.amc")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_quiet_is_documented(self):
        for command in ("fit", "loop", "retarget"):
            self.check_help(command)

    def test_fit(self):
        self.check_job(["fit", self.asf, self.run_amc, "--tolerance", "0.01"],
                       ["fit: encoding channels, round 1", "fit: checking frames, round 1"])

    def test_a_narrow_terminal_cuts_the_line_short(self):
        # Every line fit draws ("fit: checking frames, round 1: 12/240 (5%)") is wider than 30
        # columns: each is cut to 29 characters, one short of the width, so it never wraps.
        status, _, terminal = run_on_terminal("fit", self.asf, self.run_amc, "--tolerance", "0.01",
                                              columns=30)
        self.assertEqual(status, 0, terminal)
        drawn = [text for text in terminal.split("\r") if text.strip()]
        self.assertTrue(drawn, repr(terminal))
        for text in drawn:
            self.assertTrue(text.startswith("fit: "), repr(text))
            self.assertEqual(len(text), 29, repr(text))

    def test_loop_auto(self):
        # The run is all action: auto searches every window, with a note in the report and
        # nothing on stderr (check_job: stderr stays empty).
        self.check_job(["loop", self.asf, self.run_amc, "--loop", "auto", "--json"],
                       ["loop search: scoring windows", "loop search: checking seams",
                        "loop: building the loop"])

    def test_loop_with_an_explicit_window_only_builds(self):
        status, _, terminal = run_on_terminal("loop", self.asf, self.run_amc, "--loop", "0:120")
        self.assertEqual(status, 0, terminal)
        self.assertIn("loop: building the loop", terminal)
        self.assertNotIn("loop search", terminal)

    def test_retarget(self):
        self.check_job(["retarget", self.asf, self.walk_amc, "--leg-scale", "0.8", "--json"],
                       ["retarget: solving planted frames, round 1",
                        "retarget: smoothing corrections, round 1"])

    def test_an_error_starts_on_a_clean_line(self):
        # The root rises 10 units a second, so no window is loopable: the search scores every
        # window (drawing its progress) and then fails.
        rising = os.path.join(self.tmp.name, "rising.amc")
        frame = -1
        with open(self.run_amc, encoding="utf-8") as source, \
                open(rising, "w", encoding="utf-8") as out:
            for line in source:
                words = line.split()
                if len(words) == 1 and words[0].isdigit():
                    frame += 1
                elif words and words[0] == "root":
                    words[2] = repr(float(words[2]) + 10.0 * frame / 120.0)
                    line = " ".join(words) + "\n"
                out.write(line)
        status, _, terminal = run_on_terminal("loop", self.asf, rising, "--loop", "auto")
        self.assertEqual(status, 2, terminal)
        self.assertIn("loop search: scoring windows", terminal)
        drawn, error = terminal.split("mocap: error:")
        self.assertIn("nothing loopable", error)
        self.assertTrue(drawn.endswith("\r"), repr(drawn[-80:]))
        self.assertEqual(drawn.split("\r")[-2].strip(), "", "the line is erased before the error")


class SharedData(ProgressChecks):
    def setUp(self):
        if not have_data():
            self.skipTest("shared data directory not found")

    def test_long_dance_fit_and_loop(self):
        asf = mocap_file("gsimchoni_mocap/lambada.asf")
        amc = mocap_file("gsimchoni_mocap/lambada.amc")
        self.check_job(["fit", asf, amc, "--tolerance", "0.01", "--json"],
                       ["fit: checking frames, round 1"])
        self.check_job(["loop", asf, amc, "--loop", "auto-any"], ["loop search: scoring windows"])

    def test_run_retarget(self):
        self.check_job(["retarget", mocap_file("cmu_09/09-run.asf"),
                        mocap_file("cmu_09/09_06-run.amc"), "--leg-scale", "1.2"],
                       ["retarget: solving planted frames, round 1"])


if __name__ == "__main__":
    raise SystemExit(main(Synthetic, SharedData))
