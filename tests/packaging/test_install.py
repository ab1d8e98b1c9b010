#!/usr/bin/env python3
"""`cmake --install` into a temporary prefix, then use only what it installed: the layout, the
CMake package (find_package(mocapd 0.1 CONFIG REQUIRED) with mocap::client, the static client
and mocap::motion), the pkg-config files (shared and --static), every installed header compiled
on its own with only the prefix on the include path, the man pages and the bash completion. The
programs built outside the tree talk to the installed mocapd and must print the pose the
installed mocapctl prints."""

import gzip
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from packaging_support import (Mocapd, environment_with, parse_args, pose_lines,  # noqa: E402
                               run)

ARGS = None
PREFIX = None  # pathlib.Path of the temporary install prefix
WORK = None    # temporary folder for consumer builds
SERVER = None  # Mocapd started from the prefix
PROGRAMS = ("mocapd", "mocap", "mocapctl", "mocap-view", "mocap-conformance")
CONSUMER_DIR = pathlib.Path(__file__).resolve().parent / "consumer"


def setUpModule():
    global PREFIX, WORK, SERVER
    WORK = tempfile.TemporaryDirectory(prefix="mocap-install-test-")
    PREFIX = pathlib.Path(WORK.name) / "prefix"
    run(["cmake", "--install", ARGS.build_dir, "--prefix", PREFIX])
    SERVER = Mocapd(PREFIX / ARGS.bindir / "mocapd")


def tearDownModule():
    if SERVER is not None:
        SERVER.stop()
    WORK.cleanup()


def soversion(version):
    major, minor, _ = version.split(".")
    return f"{major}.{minor}" if major == "0" else major


def installed_mocapctl_pose(endpoint):
    output = run([PREFIX / ARGS.bindir / "mocapctl", "--server", endpoint, "query", "demo",
                  "--times", "0.5", "--bones", "0"])
    lines = pose_lines(output)
    if len(lines) != 1:
        raise AssertionError(f"mocapctl query printed no single root line:\n{output}")
    return lines[0]


def library_env():
    # The consumers link the installed shared libraries; the prefix is no system directory.
    return environment_with(LD_LIBRARY_PATH=PREFIX / ARGS.libdir)


class Layout(unittest.TestCase):
    def test_programs(self):
        for program in PROGRAMS:
            path = PREFIX / ARGS.bindir / program
            self.assertTrue(path.is_file(), f"{path} not installed")
            self.assertTrue(path.stat().st_mode & 0o111, f"{path} not executable")

    def test_libraries_shared_with_soname_and_static(self):
        libdir = PREFIX / ARGS.libdir
        so = soversion(ARGS.version)
        for name in ("mocap_client", "mocap_protocol"):
            real = libdir / f"lib{name}.so.{ARGS.version}"
            self.assertTrue(real.is_file(), f"{real} not installed")
            self.assertEqual((libdir / f"lib{name}.so.{so}").resolve(), real.resolve())
            self.assertEqual((libdir / f"lib{name}.so").resolve(), real.resolve())
            dynamic = run(["readelf", "-d", real])
            self.assertIn(f"Library soname: [lib{name}.so.{so}]", dynamic)
            self.assertNotRegex(dynamic, r"\((RPATH|RUNPATH)\)")
        # The shared client uses the shared protocol library, not a second copy of it.
        self.assertIn(f"Shared library: [libmocap_protocol.so.{so}]",
                      run(["readelf", "-d", libdir / f"libmocap_client.so.{ARGS.version}"]))
        for name in ("mocap_client", "mocap_protocol", "mocap_motion", "mocap_net"):
            self.assertTrue((libdir / f"lib{name}.a").is_file(), f"lib{name}.a not installed")

    def test_headers_are_the_public_ones_only(self):
        include = PREFIX / ARGS.includedir / "mocap"
        self.assertEqual(sorted(p.name for p in include.iterdir()),
                         ["client", "motion", "net", "protocol"])
        self.assertTrue((include / "client" / "client.hpp").is_file())

    def test_installed_headers_include_only_installed_headers(self):
        # Checked on the text too, so a copy of the headers elsewhere on the system (say
        # /usr/local/include) cannot hide a missing one from the compile checks below.
        include_root = PREFIX / ARGS.includedir
        missing = []
        for header in include_root.rglob("*.hpp"):
            for line_number, line in enumerate(header.read_text().splitlines(), 1):
                match = re.match(r'\s*#\s*include\s*[<"](mocap/[^>"]+)[>"]', line)
                if match and not (include_root / match.group(1)).is_file():
                    missing.append(f"{header.relative_to(include_root)}:{line_number}: "
                                   f"{match.group(1)} is not installed")
        self.assertEqual(missing, [])

    def test_package_files_name_no_build_or_source_path(self):
        for pattern in ("cmake/mocapd/*.cmake", "pkgconfig/*.pc"):
            files = list((PREFIX / ARGS.libdir).glob(pattern))
            self.assertTrue(files, f"no {pattern} installed")
            for path in files:
                text = path.read_text()
                for tree in (ARGS.source_dir.resolve(), ARGS.build_dir.resolve()):
                    self.assertNotIn(str(tree), text, f"{path} names {tree}")

    def test_config_unit_udev_rigs_docs(self):
        installed_config = PREFIX / ARGS.sysconfdir / "mocapd" / "mocapd.toml"
        self.assertEqual(installed_config.read_text(),
                         (ARGS.source_dir / "config" / "mocapd.reference.toml").read_text())
        unit = (PREFIX / "lib" / "systemd" / "system" / "mocapd.service").read_text()
        self.assertNotRegex(unit, r"@MOCAP_[A-Z_]+@", "an @MOCAP_...@ path was left unfilled")
        exec_start = re.search(r"^ExecStart=(\S+)", unit, re.MULTILINE)
        self.assertIsNotNone(exec_start, unit)
        self.assertEqual(exec_start.group(1), str(PREFIX / ARGS.bindir / "mocapd"))
        self.assertIn(f"--config {installed_config}", unit)
        # The TLS keys' folder beside the config, empty (docs/server.md "Running as a service").
        tls = installed_config.parent / "tls"
        self.assertTrue(tls.is_dir(), f"{tls} not installed")
        self.assertEqual(list(tls.iterdir()), [], f"{tls} is not empty")
        self.assertTrue(list((PREFIX / "lib" / "udev" / "rules.d").glob("*.rules")))
        for sysusers in (ARGS.source_dir / "config" / "systemd").glob("*.sysusers"):
            installed = PREFIX / "lib" / "sysusers.d" / f"{sysusers.stem}.conf"
            self.assertEqual(installed.read_text(), sysusers.read_text())
        docdir = PREFIX / ARGS.docdir
        for relative in ("README.md", "copyright", "changelog.gz", "protocol/SPEC.md",
                         "docs/server.md", "docs/packaging.md", "examples/rigs/sim.toml"):
            self.assertTrue((docdir / relative).is_file(), f"{docdir / relative} not installed")

    def test_man_pages(self):
        if ARGS.man_pages != "1":
            self.skipTest("configured with MOCAP_MAN_PAGES=OFF")
        for program in PROGRAMS:
            page = PREFIX / ARGS.mandir / "man1" / f"{program}.1.gz"
            self.assertTrue(page.is_file(), f"{page} not installed")
            text = gzip.decompress(page.read_bytes()).decode()
            self.assertRegex(text, rf'(?m)^\.TH {re.escape(program.upper())} "1"', program)
            self.assertNotIn("build/bin", text, f"{program}.1 names the build tree")
        mocapd = gzip.decompress((PREFIX / ARGS.mandir / "man1" / "mocapd.1.gz").read_bytes())
        self.assertIn(rb"\-\-listen", mocapd)
        mocapctl = gzip.decompress((PREFIX / ARGS.mandir / "man1" / "mocapctl.1.gz").read_bytes())
        # Each subcommand's own --help is in the page.
        self.assertIn(b".SS query", mocapctl)
        self.assertIn(rb"\-\-times", mocapctl)


class BashCompletion(unittest.TestCase):
    def complete(self, *words):
        """The candidates the installed completion offers for the last of `words`."""
        completions = PREFIX / ARGS.datadir / "bash-completion" / "completions"
        script = (f'source "{completions / words[0]}"\n'
                  'COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1))\n'
                  '_mocap_complete\n'
                  'printf "%s\\n" "${COMPREPLY[@]}"\n')
        env = environment_with(PATH=f"{PREFIX / ARGS.bindir}:{environment_with()['PATH']}")
        return run(["bash", "-c", script, "completion", *words], env=env).split()

    def test_installed_for_each_command(self):
        completions = PREFIX / ARGS.datadir / "bash-completion" / "completions"
        for command in ("mocap", "mocapctl", "mocapd"):
            self.assertTrue((completions / command).is_file(), f"no completion for {command}")

    def test_subcommands_options_and_choices(self):
        self.assertEqual(self.complete("mocapctl", "qu"), ["query"])
        self.assertIn("retarget", self.complete("mocap", ""))
        self.assertIn("--server", self.complete("mocapctl", "--se"))
        self.assertIn("--times", self.complete("mocapctl", "query", "--t"))
        self.assertEqual(self.complete("mocapctl", "query", "--mode", ""), ["raw", "fit", "loop"])
        self.assertIn("debug", self.complete("mocapd", "--log-level", ""))
        self.assertIn("--listen", self.complete("mocapd", "--li"))
        # A file argument is left to readline's file name completion.
        self.assertEqual(self.complete("mocapd", "--config", ""), [])


class CMakePackage(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.build = pathlib.Path(WORK.name) / "cmake-consumer"
        run(["cmake", "-S", CONSUMER_DIR, "-B", cls.build, "-G", "Ninja",
             f"-DCMAKE_PREFIX_PATH={PREFIX}", "-DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF",
             "-DCMAKE_BUILD_TYPE=Release"])
        run(["cmake", "--build", cls.build, "-j", "2"])

    def test_client_shared_prints_the_installed_servers_pose(self):
        output = run([self.build / "print_pose", SERVER.unix_endpoint], env=library_env())
        self.assertRegex(output, r"^clip demo protocol \d+ bones \d+\n")
        self.assertEqual(pose_lines(output), [installed_mocapctl_pose(SERVER.unix_endpoint)])
        # Linked against the installed shared library, not a static copy.
        self.assertIn("libmocap_client.so", run(["ldd", self.build / "print_pose"],
                                                env=library_env()))

    def test_client_static_needs_no_shared_library(self):
        output = run([self.build / "print_pose_static", SERVER.tcp_endpoint])
        self.assertEqual(pose_lines(output), [installed_mocapctl_pose(SERVER.tcp_endpoint)])
        self.assertNotIn("libmocap", run(["ldd", self.build / "print_pose_static"]))

    def test_motion_evaluates_offline(self):
        bones = run([self.build / "count_bones"])
        served = run([self.build / "print_pose_static", SERVER.tcp_endpoint])
        # The demo clip is the synthetic skeleton: the server and the library agree.
        self.assertEqual(bones.split(), served.splitlines()[0].split()[-2:])

    def test_a_later_minor_version_is_not_compatible_while_major_is_0(self):
        major, minor, _ = ARGS.version.split(".")
        if major != "0":
            self.skipTest("SameMajorVersion from 1.0")
        result = subprocess.run(
            ["cmake", "-S", CONSUMER_DIR, "-B", pathlib.Path(WORK.name) / "too-new", "-G",
             "Ninja", f"-DCMAKE_PREFIX_PATH={PREFIX}", f"-DREQUESTED_VERSION=0.{int(minor) + 1}"],
            capture_output=True, text=True)
        self.assertNotEqual(result.returncode, 0, result.stdout)
        self.assertRegex(result.stderr, r'compatible\s+with\s+requested\s+version\s+"0\.\d+"')


class PkgConfig(unittest.TestCase):
    def pkg_config(self, *args):
        # PKG_CONFIG_LIBDIR replaces the system search path: only the prefix's .pc files count.
        env = environment_with(PKG_CONFIG_LIBDIR=PREFIX / ARGS.libdir / "pkgconfig")
        return run(["pkg-config", *args], env=env).split()

    def compile(self, output, libs):
        if shutil.which("pkg-config") is None:
            self.skipTest("pkg-config is not installed")
        cflags = self.pkg_config("--cflags", "mocap-client")
        binary = pathlib.Path(WORK.name) / output
        run(["c++", "-std=c++20", CONSUMER_DIR / "print_pose.cpp", *cflags, "-o", binary,
             *libs])
        return binary

    def test_version(self):
        self.assertEqual(self.pkg_config("--modversion", "mocap-client"), [ARGS.version])

    def test_shared(self):
        binary = self.compile("print_pose_pkgconfig", self.pkg_config("--libs", "mocap-client"))
        output = run([binary, SERVER.tcp_endpoint], env=library_env())
        self.assertEqual(pose_lines(output), [installed_mocapctl_pose(SERVER.tcp_endpoint)])

    def test_static(self):
        # --static adds Libs.private: the archives the static client links.
        libraries = self.pkg_config("--static", "--libs-only-l", "mocap-client")
        self.assertIn("-lmocap_net", libraries)
        libs = (self.pkg_config("--static", "--libs-only-L", "mocap-client") + ["-Wl,-Bstatic"]
                + libraries + ["-Wl,-Bdynamic"]
                + self.pkg_config("--static", "--libs-only-other", "mocap-client"))
        binary = self.compile("print_pose_pkgconfig_static", libs)
        output = run([binary, SERVER.unix_endpoint])
        self.assertEqual(pose_lines(output), [installed_mocapctl_pose(SERVER.unix_endpoint)])


if __name__ == "__main__":
    ARGS, argv = parse_args()
    unittest.main(argv=argv, verbosity=2)
