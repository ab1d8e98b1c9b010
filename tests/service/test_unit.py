#!/usr/bin/env python3
"""The systemd unit, config/systemd/mocapd.service (docs/server.md "Running as a service").

Fills its @...@ paths in the way `cmake --install` does (packaging/install_time.cmake), with the
build tree's mocapd, then:
- `systemd-analyze verify` passes: the unit parses, ExecStart/ExecReload exist and are
  executable, the man page Documentation= names exists (when man pages are built);
- `systemd-analyze security --offline` rates its exposure at most MAX_EXPOSURE;
- it can drive every backend: a dedicated user in the groups the udev rules grant, the device
  classes those rules cover allowed, AF_CAN and AF_NETLINK, real-time priority permitted,
  Type=notify with a watchdog;
- the sysusers file creates the user and the groups the unit names;
- the TLS keys stay private: the service's group is the one the package gives /etc/mocapd/tls
  to (packaging/debian/postinst), /etc is read-only to it, and its umask keeps what it creates
  from other users.
Exit 77 (skipped) when systemd-analyze is missing or cannot verify even a trivial unit here.
"""

import argparse
import gzip
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SKIP = 77
# Tenths, as `systemd-analyze security --threshold` counts (the unit rates 2.3 "OK"). A service
# that serves the network and drives devices cannot get much lower; dropping the syscall filter,
# the capability bound or the namespace protections takes it above this.
MAX_EXPOSURE = 30
# The highest SCHED_FIFO priority the config accepts (server/daemon/config.cpp: 0..99).
HIGHEST_CONFIG_PRIORITY = 99
# udev SUBSYSTEM -> the device class (/proc/devices name) DeviceAllow= must list for its nodes.
DEVICE_CLASS_OF_SUBSYSTEM = {"hidraw": "char-hidraw", "usb": "char-usb_device"}
# The .deb's postinst, which gives /etc/mocapd/tls to the group that reads the TLS keys.
POSTINST = Path(__file__).resolve().parents[2] / "packaging" / "debian" / "postinst"
PLACEHOLDERS = ("MOCAP_INSTALL_FULL_BINDIR", "MOCAP_INSTALL_FULL_SYSCONFDIR",
                "MOCAP_INSTALL_FULL_DOCDIR")

failures = []


def check(condition, message):
    if not condition and message not in failures:
        failures.append(message)


def parse_unit(text):
    """{section: {key: [values in order]}}; an empty assignment resets the list, as in systemd."""
    sections, section = {}, None
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith(("#", ";")):
            continue
        if line.startswith("["):
            section = sections.setdefault(line.strip("[]"), {})
            continue
        key, _, value = line.partition("=")
        values = section.setdefault(key.strip(), [])
        if value.strip():
            values.append(value.strip())
        else:
            values.clear()
    return sections


def fill_in(template, bindir, sysconfdir, docdir):
    text = template
    for name, value in zip(PLACEHOLDERS, (bindir, sysconfdir, docdir)):
        text = text.replace(f"@{name}@", str(value))
    left = re.findall(r"@[A-Za-z_][A-Za-z0-9_]*@", text)
    # install_time.cmake's configure_file would make an unknown placeholder empty.
    check(not left, f"placeholders install_time.cmake does not fill in: {left}")
    return text


def run(argv, env=None):
    result = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=60)
    return result.returncode, (result.stdout + result.stderr).strip()


def verify_works_here(analyze, folder):
    """Whether `systemd-analyze verify` can run in this environment at all."""
    probe = folder / "mocapd-probe.service"
    probe.write_text("[Service]\nType=oneshot\nExecStart=/bin/true\n")
    code, output = run([analyze, "verify", "--man=no", str(probe)])
    probe.unlink()
    return code == 0, output


def udev_rules(path):
    """[(subsystem, group)] of every rule that sets GROUP=."""
    rules = []
    for line in Path(path).read_text().splitlines():
        if line.lstrip().startswith("#") or "GROUP=" not in line:
            continue
        subsystem = re.search(r'SUBSYSTEM=="([^"]+)"', line)
        group = re.search(r'GROUP="([^"]+)"', line)
        rules.append((subsystem.group(1) if subsystem else None, group.group(1)))
    return rules


def check_unit_contents(service, rules, sysusers_text):
    def values(key):
        return [v for value in service.get(key, []) for v in value.split()]

    def last(key):
        return service.get(key, [""])[-1] if service.get(key) else ""

    check(last("Type") == "notify", f"Type={last('Type')}: mocapd sends READY=1 (Type=notify)")
    check(last("WatchdogSec") not in ("", "0", "infinity"),
          "WatchdogSec unset: mocapd's I/O thread pings the watchdog")
    check(last("User") == "mocapd", f"User={last('User')}: the unit runs as the mocapd user")
    check(last("DynamicUser") in ("", "no", "false"),
          "DynamicUser: a dynamic user cannot be in the udev rules' group")
    check(last("PrivateDevices") in ("", "no", "false"),
          "PrivateDevices hides hidraw and /dev/bus/usb")

    groups = {last("Group")} | set(values("SupplementaryGroups"))
    allowed = {value.split()[0]: value.split()[1:] for value in service.get("DeviceAllow", [])}
    for subsystem, group in rules:
        check(group in groups, f"udev rules give {subsystem} devices to group {group}, "
                               f"which the unit's Group/SupplementaryGroups ({sorted(groups)}) lack")
        wanted = DEVICE_CLASS_OF_SUBSYSTEM.get(subsystem)
        check(wanted is not None, f"udev rules cover subsystem {subsystem}: add its device class")
        if wanted:
            check(wanted in allowed and "rw" in "".join(allowed[wanted]),
                  f"DeviceAllow={wanted} rw missing: the {subsystem} nodes cannot be opened")
    check(last("DevicePolicy") in ("closed", "strict"),
          "DevicePolicy: only the listed devices (plus the standard pseudo ones) may be opened")

    families = set(values("RestrictAddressFamilies"))
    for family in ("AF_INET", "AF_INET6", "AF_UNIX", "AF_CAN", "AF_NETLINK"):
        check(family in families, f"RestrictAddressFamilies lacks {family}")

    rtprio = last("LimitRTPRIO")
    check(rtprio == "infinity" or (rtprio.isdigit() and int(rtprio) >= HIGHEST_CONFIG_PRIORITY),
          f"LimitRTPRIO={rtprio}: the config may ask for SCHED_FIFO {HIGHEST_CONFIG_PRIORITY}")
    check(last("LimitMEMLOCK") == "infinity",
          "LimitMEMLOCK=infinity: real-time threads lock memory (mlockall)")
    check(last("RestrictRealtime") in ("", "no", "false"), "RestrictRealtime forbids SCHED_FIFO")

    check_key_privacy(service, last)

    entries = [line.split() for line in sysusers_text.splitlines()
               if line.strip() and not line.lstrip().startswith("#")]
    check(["u", "mocapd"] in [entry[:2] for entry in entries],
          "the sysusers file does not create the mocapd user")
    made_groups = {entry[1] for entry in entries if entry[0] in ("u", "g")}
    for group in groups:
        check(group in made_groups, f"the sysusers file does not create group {group}")


def check_key_privacy(service, last):
    """The key in /etc/mocapd/tls (root:mocapd 0640) is readable by the service through its
    group only, and the service can neither change it nor leave files open to others."""
    check(last("Group") == "mocapd", f"Group={last('Group')}: the service reads its TLS key "
                                     "through group mocapd (root:mocapd 0640)")
    override = re.search(r"dpkg-statoverride --update --add root (\S+) 0750 /etc/mocapd/tls",
                         POSTINST.read_text())
    check(override and override.group(1) == last("Group"),
          f"{POSTINST} does not give /etc/mocapd/tls to the unit's Group={last('Group')}")
    check(last("ProtectSystem") == "strict",
          "ProtectSystem=strict: /etc, and the TLS key in it, read-only to the service")
    writable = [path for value in service.get("ReadWritePaths", []) for path in value.split()]
    check(not [path for path in writable if path.lstrip("-+") in ("/", "/etc")
               or path.lstrip("-+").startswith("/etc/")],
          f"ReadWritePaths={writable} lets the service write /etc (its TLS key)")
    umask = last("UMask")
    check(re.fullmatch(r"0?[0-7]{3}", umask) is not None and int(umask, 8) & 0o027 == 0o027,
          f"UMask={umask or '(systemd default 0022)'}: files the service creates must not be "
          "group-writable or open to other users (0027)")


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--unit", required=True)
    parser.add_argument("--udev-rules", required=True)
    parser.add_argument("--sysusers", required=True)
    parser.add_argument("--mocapd", required=True)
    parser.add_argument("--doc-dir", required=True)
    parser.add_argument("--man-page", default="")
    args = parser.parse_args()

    template = Path(args.unit).read_text()
    rules = udev_rules(args.udev_rules)
    check(rules, f"{args.udev_rules}: no rule sets GROUP=")
    with tempfile.TemporaryDirectory(prefix="mocapd-unit-") as temporary:
        folder = Path(temporary)
        bindir = folder / "bin"
        bindir.mkdir()
        # The unit names P/bin/mocapd: the build tree's, linked into a stand-in prefix.
        os.symlink(Path(args.mocapd).resolve(), bindir / "mocapd")
        unit_text = fill_in(template, bindir, folder / "etc", args.doc_dir)
        unit = folder / "mocapd.service"
        unit.write_text(unit_text)
        check_unit_contents(parse_unit(unit_text).get("Service", {}), rules,
                            Path(args.sysusers).read_text())

        analyze = shutil.which("systemd-analyze")
        if analyze is None:
            print("SKIP: systemd-analyze not found (Debian package systemd; "
                  "scripts/install-deps.sh installs it)")
            return SKIP
        works, output = verify_works_here(analyze, folder)
        if not works:
            print(f"SKIP: systemd-analyze verify cannot run here:\n{output}")
            return SKIP

        env = dict(os.environ)
        man = "no"
        if args.man_page and Path(args.man_page).is_file() and shutil.which("man"):
            # Documentation=man:mocapd(1) must resolve: the built page, in a man tree.
            man_tree = folder / "man" / "man1"
            man_tree.mkdir(parents=True)
            shutil.copy(args.man_page, man_tree / "mocapd.1.gz")
            with gzip.open(man_tree / "mocapd.1.gz") as page:
                check(b".TH MOCAPD" in page.read().upper(), f"{args.man_page}: no man page")
            env["MANPATH"] = str(folder / "man")
            man = "yes"
        else:
            print("note: no built man page (MOCAP_MAN_PAGES=OFF?): man:mocapd(1) not checked")
        code, output = run([analyze, "verify", f"--man={man}", str(unit)], env)
        own = [line for line in output.splitlines() if "mocapd" in line]
        check(code == 0 and not own,
              f"systemd-analyze verify (exit {code}):\n{output}\n--- unit:\n{unit_text}")

        code, output = run([analyze, "security", "--offline=true",
                            f"--threshold={MAX_EXPOSURE}", str(unit)])
        exposure = re.search(r"Overall exposure level for mocapd.service: ([0-9.]+)", output)
        exposed = "\n".join(line for line in output.splitlines() if "\u2717" in line)
        check(code == 0, f"exposure {exposure.group(1) if exposure else '?'} is above "
                         f"{MAX_EXPOSURE / 10}; what it counts:\n{exposed or output}")
        if exposure:
            print(f"exposure {exposure.group(1)} (at most {MAX_EXPOSURE / 10})")

    for failure in failures:
        print(f"FAIL: {failure}")
    if failures:
        return 1
    print("unit verified")
    return 0


if __name__ == "__main__":
    sys.exit(main())
