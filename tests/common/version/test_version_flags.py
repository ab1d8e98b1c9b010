"""Every program's --version: exit 0 and three lines on stdout, "NAME VERSION" with the version
CMake has (project() VERSION), "protocol version N" and "git DESCRIPTION", the same description in
every program and, in a git checkout, one that names a commit of that checkout. Also the
generator of the description on its own: "unknown" outside a checkout (a source tarball, also one
unpacked inside some other repository) and a configured MOCAP_GIT_DESCRIPTION used as it is.

    test_version_flags.py --version 0.1.0 --protocol-version 1 --source-dir DIR
        --cmake CMAKE --generator common/version/git_description.cmake
        [--configured-description=TEXT] --program NAME=PATH...
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest


def command_line():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--version", required=True)
    parser.add_argument("--protocol-version", required=True)
    parser.add_argument("--source-dir", required=True)
    parser.add_argument("--cmake", required=True)
    parser.add_argument("--generator", required=True)
    parser.add_argument("--configured-description", default="")
    parser.add_argument("--program", action="append", default=[], metavar="NAME=PATH")
    return parser.parse_args()


ARGS = command_line()
PROGRAMS = dict(item.split("=", 1) for item in ARGS.program)


def git(*args, cwd=None):
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)


def is_git_checkout_top(directory):
    if shutil.which("git") is None:
        return False
    top = git("rev-parse", "--show-toplevel", cwd=directory)
    return top.returncode == 0 and os.path.realpath(top.stdout.strip()) == os.path.realpath(
        directory)


def described_commit(description):
    """The commit a `git describe --always --dirty` output names: its -gHASH, a bare HASH, or
    the tag it is."""
    description = re.sub(r"-dirty$", "", description)
    match = re.search(r"-g([0-9a-f]{4,})$", description)
    if match:
        return match.group(1)
    return description  # a bare abbreviated hash, or an exact tag


def version_output(path):
    env = dict(os.environ)
    env.pop("DISPLAY", None)  # --version must not need a display (mocap-view) or a server
    env.pop("WAYLAND_DISPLAY", None)
    return subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30,
                          env=env, stdin=subprocess.DEVNULL)


class VersionFlag(unittest.TestCase):
    def test_programs_were_given(self):
        for name in ("mocapd", "mocap", "mocapctl", "mocap-conformance"):
            self.assertIn(name, PROGRAMS, f"{name} is always built; CMake must pass it")

    def test_every_program_prints_name_version_protocol_and_git(self):
        descriptions = set()
        for name, path in sorted(PROGRAMS.items()):
            with self.subTest(program=name):
                result = version_output(path)
                self.assertEqual(result.returncode, 0, result.stderr)
                self.assertEqual(result.stderr, "")
                lines = result.stdout.split("\n")
                self.assertEqual(len(lines), 4, repr(result.stdout))  # 3 lines, final newline
                self.assertEqual(lines[0], f"{name} {ARGS.version}")
                self.assertEqual(lines[1], f"protocol version {ARGS.protocol_version}")
                self.assertRegex(lines[2], r"^git .+$")
                self.assertEqual(lines[3], "")
                descriptions.add(lines[2][len("git "):])
        self.assertEqual(len(descriptions), 1, f"programs disagree: {descriptions}")
        description = descriptions.pop()
        if ARGS.configured_description:
            self.assertEqual(description, ARGS.configured_description)
        elif is_git_checkout_top(ARGS.source_dir):
            self.assertNotEqual(description, "unknown", "built from a git checkout")
            commit = described_commit(description)
            exists = git("cat-file", "-e", f"{commit}^{{commit}}", cwd=ARGS.source_dir)
            self.assertEqual(exists.returncode, 0,
                             f"'{description}' names no commit of {ARGS.source_dir}")
        else:
            self.assertEqual(description, "unknown")


class GitDescriptionGenerator(unittest.TestCase):
    def generate(self, source_dir, description=""):
        with tempfile.TemporaryDirectory() as out:
            output = os.path.join(out, "git_description.cpp")
            result = subprocess.run(
                [ARGS.cmake, f"-DGIT={shutil.which('git') or ''}", f"-DSOURCE_DIR={source_dir}",
                 f"-DDESCRIPTION={description}", f"-DOUTPUT={output}", "-P", ARGS.generator],
                capture_output=True, text=True, timeout=60)
            self.assertEqual(result.returncode, 0, result.stderr)
            with open(output, encoding="utf-8") as generated:
                text = generated.read()
        match = re.search(r'git_description\(\) noexcept \{ return "((?:[^"\\]|\\.)*)"; \}', text)
        self.assertIsNotNone(match, text)
        return match.group(1)

    def test_a_directory_outside_any_checkout_is_unknown(self):
        with tempfile.TemporaryDirectory() as tarball:
            self.assertEqual(self.generate(tarball), "unknown")

    def test_a_tarball_unpacked_inside_another_repository_is_unknown(self):
        if shutil.which("git") is None:
            self.skipTest("git is not installed")
        with tempfile.TemporaryDirectory() as repository:
            self.assertEqual(git("init", "-q", cwd=repository).returncode, 0)
            unpacked = os.path.join(repository, "mocapd-0.1.0")
            os.mkdir(unpacked)
            self.assertEqual(self.generate(unpacked), "unknown")

    def test_a_checkout_is_described_like_git_describe(self):
        if shutil.which("git") is None:
            self.skipTest("git is not installed")
        with tempfile.TemporaryDirectory() as repository:
            config = ["-c", "user.name=t", "-c", "user.email=t@example.invalid"]
            self.assertEqual(git("init", "-q", cwd=repository).returncode, 0)
            with open(os.path.join(repository, "f"), "w", encoding="utf-8") as f:
                f.write("1\n")
            git("add", "f", cwd=repository)
            self.assertEqual(git(*config, "commit", "-q", "-m", "one", cwd=repository).returncode,
                             0)
            git(*config, "tag", "-a", "v9.8.7", "-m", "v9.8.7", cwd=repository)
            self.assertEqual(self.generate(repository), "v9.8.7")
            with open(os.path.join(repository, "f"), "w", encoding="utf-8") as f:
                f.write("2\n")
            self.assertEqual(self.generate(repository), "v9.8.7-dirty")

    def test_a_configured_description_is_used_as_it_is(self):
        with tempfile.TemporaryDirectory() as tarball:
            self.assertEqual(self.generate(tarball, 'debian/0.1.0-1 "x"'),
                             'debian/0.1.0-1 \\"x\\"')


if __name__ == "__main__":
    sys.argv = sys.argv[:1]
    unittest.main(verbosity=2)
