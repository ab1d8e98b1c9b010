#!/usr/bin/env python3
"""`cpack -G DEB` from the build tree: the package's name, control fields (computed dependencies,
the conffile, maintainer scripts, shlibs), its files (among them the empty /etc/mocapd/tls, which
postinst gives to root:mocapd 0750), the unpacked mocapd and mocapctl serving
and querying a pose, and lintian: no error, and every warning it reports is one that
docs/packaging.md names and explains."""

import pathlib
import re
import shutil
import sys
import tempfile
import unittest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from packaging_support import SKIP, Mocapd, parse_args, pose_lines, run  # noqa: E402

ARGS = None
WORK = None
DEB = None   # pathlib.Path of the built package
ROOT = None  # where it is unpacked


def setUpModule():
    global WORK, DEB, ROOT
    WORK = tempfile.TemporaryDirectory(prefix="mocap-package-test-")
    out = pathlib.Path(WORK.name) / "out"
    run(["cpack", "-G", "DEB", "--config", ARGS.build_dir / "CPackConfig.cmake", "-B", out])
    arch = run(["dpkg", "--print-architecture"]).strip()
    DEB = out / f"mocapd_{ARGS.version}_{arch}.deb"
    if not DEB.is_file():
        raise AssertionError(f"cpack wrote {sorted(p.name for p in out.glob('*.deb'))}, "
                             f"not {DEB.name}")
    ROOT = pathlib.Path(WORK.name) / "root"
    run(["dpkg-deb", "-x", DEB, ROOT])


def tearDownModule():
    WORK.cleanup()


def control_file(name):
    control = pathlib.Path(WORK.name) / "control"
    if not control.exists():
        run(["dpkg-deb", "-e", DEB, control])
    return (control / name).read_text()


class Control(unittest.TestCase):
    def field(self, name):
        return run(["dpkg-deb", "-f", DEB, name]).strip()

    def test_name_version_and_computed_dependencies(self):
        self.assertEqual(self.field("Package"), "mocapd")
        self.assertEqual(self.field("Version"), ARGS.version)
        depends = self.field("Depends")
        # dpkg-shlibdeps: the C and C++ runtimes and the libraries the programs link.
        for library in ("libc6", "libstdc++6", "libhidapi-hidraw0", "libusb-1.0-0"):
            self.assertRegex(depends, rf"(^|, ){re.escape(library)} \(>= ", depends)
        self.assertRegex(depends, r"(^|, )adduser($|,)")

    def test_config_is_a_conffile(self):
        self.assertEqual(control_file("conffiles").split(), ["/etc/mocapd/mocapd.toml"])

    def test_maintainer_scripts_create_the_system_user(self):
        postinst = control_file("postinst")
        self.assertRegex(postinst, r"adduser --system --group [^\n]*\\\n[^\n]* mocapd\n")
        self.assertIn("deb-systemd-helper", postinst)
        self.assertIn("deb-systemd-invoke stop", control_file("prerm"))
        for script in ("postinst", "prerm", "postrm"):
            control_file(script)  # unpacks the control area
            run(["sh", "-n", pathlib.Path(WORK.name) / "control" / script])

    def test_maintainer_scripts_give_the_tls_folder_to_the_service_group(self):
        # root:mocapd 0750 through dpkg-statoverride, once the user exists, only when no
        # override is recorded (so a reinstall or an administrator's choice is left alone);
        # forgotten on purge.
        postinst = control_file("postinst")
        add = "dpkg-statoverride --update --add root mocapd 0750 /etc/mocapd/tls"
        self.assertRegex(postinst, r"if ! dpkg-statoverride --list /etc/mocapd/tls >/dev/null; "
                                   r"then\n\s*" + re.escape(add) + r"\n\s*fi\n", postinst)
        self.assertLess(postinst.index("adduser --system"), postinst.index(add))
        purge = control_file("postrm").split('if [ "$1" = "purge" ]; then', 1)[-1]
        self.assertRegex(purge, r"if dpkg-statoverride --list /etc/mocapd/tls >/dev/null; then\n"
                                r"\s*dpkg-statoverride --remove /etc/mocapd/tls\n", purge)

    def test_shared_libraries_have_shlibs_and_the_ldconfig_trigger(self):
        major, minor, _ = ARGS.version.split(".")
        so = f"{major}.{minor}" if major == "0" else major
        shlibs = control_file("shlibs")
        for name in ("libmocap_client", "libmocap_protocol"):
            self.assertRegex(shlibs, rf"(?m)^{name} {re.escape(so)} mocapd ", shlibs)
        self.assertIn("ldconfig", control_file("triggers"))

    def test_changelog_names_this_version(self):
        first = (ARGS.source_dir / "packaging" / "debian" / "changelog").read_text().split("\n")[0]
        self.assertTrue(first.startswith(f"mocapd ({ARGS.version})"),
                        f"packaging/debian/changelog starts with {first!r}: add an entry for "
                        f"{ARGS.version}")


class Files(unittest.TestCase):
    def test_layout(self):
        for relative in ("usr/bin/mocapd", "usr/bin/mocapctl", "usr/bin/mocap",
                         "usr/bin/mocap-view", "usr/bin/mocap-conformance",
                         "etc/mocapd/mocapd.toml", "usr/lib/systemd/system/mocapd.service",
                         "usr/lib/udev/rules.d/99-mocapd.rules",
                         "usr/share/doc/mocapd/copyright", "usr/share/doc/mocapd/changelog.gz",
                         "usr/share/bash-completion/completions/mocapctl",
                         f"usr/{ARGS.libdir}/cmake/mocapd/mocapdConfig.cmake",
                         f"usr/{ARGS.libdir}/pkgconfig/mocap-client.pc",
                         "usr/include/mocap/client/client.hpp"):
            self.assertTrue((ROOT / relative).is_file(), f"{relative} not in the package")
        if ARGS.man_pages == "1":
            self.assertTrue((ROOT / "usr/share/man/man1/mocapd.1.gz").is_file())

    def test_tls_folder_is_an_empty_package_directory(self):
        # In the package (so dpkg owns it), with no key in it; 0755 as lintian wants packaged
        # folders, postinst's statoverride (checked above) closes it.
        listing = run(["dpkg-deb", "-c", DEB])
        entry = re.search(r"^(\S+) (\S+) .* \./etc/mocapd/tls/$", listing, re.MULTILINE)
        self.assertIsNotNone(entry, f"no ./etc/mocapd/tls/ in:\n{listing}")
        self.assertEqual(entry.groups(), ("drwxr-xr-x", "root/root"), entry.group(0))
        self.assertNotRegex(listing, r"\./etc/mocapd/tls/.")

    def test_unit_and_pkg_config_name_the_installed_paths(self):
        unit = (ROOT / "usr/lib/systemd/system/mocapd.service").read_text()
        self.assertIn("ExecStart=/usr/bin/mocapd --config /etc/mocapd/mocapd.toml", unit)
        pc = (ROOT / f"usr/{ARGS.libdir}/pkgconfig/mocap-client.pc").read_text()
        self.assertIn("prefix=/usr\n", pc)
        self.assertNotIn(str(pathlib.Path(WORK.name)), pc)

    def test_binaries_are_stripped(self):
        output = run(["file", ROOT / "usr/bin/mocapd"])
        self.assertIn(", stripped", output)


class UnpackedPrograms(unittest.TestCase):
    def test_version(self):
        output = run([ROOT / "usr/bin/mocapd", "--version"])
        self.assertEqual(output.splitlines()[0], f"mocapd {ARGS.version}", output)

    def test_unpacked_mocapd_answers_unpacked_mocapctl(self):
        server = Mocapd(ROOT / "usr/bin/mocapd")
        try:
            mocapctl = ROOT / "usr/bin/mocapctl"
            listed = run([mocapctl, "--server", server.unix_endpoint, "list"])
            self.assertRegex(listed, r"^demo ")
            queried = run([mocapctl, "--server", server.tcp_endpoint, "query", "demo", "--times",
                           "0.5", "--bones", "0"])
            self.assertEqual(len(pose_lines(queried)), 1, queried)
            values = [float(v) for v in pose_lines(queried)[0].split()[1:]]
            self.assertEqual(len(values), 3)
        finally:
            server.stop()


class Lintian(unittest.TestCase):
    def test_no_errors_and_only_documented_warnings(self):
        # --allow-root: CI and the developer machines run as root.
        output = run(["lintian", "--allow-root", "--no-tag-display-limit", DEB], timeout=240)
        print(output, file=sys.stderr)
        tags = re.findall(r"^([EW]): mocapd[^:]*: (\S+)", output, re.MULTILINE)
        errors = sorted({tag for kind, tag in tags if kind == "E"})
        self.assertEqual(errors, [], output)
        doc = (ARGS.source_dir / "docs" / "packaging.md").read_text()
        lintian_section = doc.split("### lintian", 1)[-1].split("\n#", 1)[0]
        documented = set(re.findall(r"^- `([a-z0-9-]+)`", lintian_section, re.MULTILINE))
        undocumented = sorted({tag for kind, tag in tags if kind == "W"} - documented)
        self.assertEqual(undocumented, [],
                         "lintian warnings not named in docs/packaging.md (fix them or say why "
                         f"they stay):\n{output}")


if __name__ == "__main__":
    ARGS, argv = parse_args()
    for tool in ("cpack", "dpkg-deb", "dpkg-shlibdeps", "lintian"):
        if shutil.which(tool) is None:
            print(f"SKIP: {tool} is not installed (scripts/install-deps.sh installs it)")
            sys.exit(SKIP)
    unittest.main(argv=argv, verbosity=2)
