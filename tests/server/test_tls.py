#!/usr/bin/env python3
"""mocapd over TLS (docs/server.md "Running on a network", protocol/SPEC.md 1.1).

A test CA and certificates are made in a temporary folder with the `openssl` command (no key is
ever committed). One scenario per CTest test (--scenario), each a few seconds:

  clients   a good client passes (Python client, mocapctl, openssl s_client shows TLSv1.3, with
            a plain Unix listener beside the TLS one); a client without a certificate, with one
            from another CA, with an expired one, and one asking for another host name are each
            refused with a clear error on both sides (the server log names the peer and the
            reason), while a session opened before them keeps streaming.
  reload    SIGHUP with a new certificate: an open session keeps streaming and answering, a new
            connection sees the new certificate; a reload with a broken key, or with a key other
            users may read, keeps the current one and logs why.
  startup   bad [server.tls] values stop mocapd (exit 2) naming the key and the file, among them
            private keys other users may read (0644, and 0640 unless root owns it); the TLS
            handshake counts against handshake_timeout_ms; the refuse-insecure-remote rule.
  conformance  the whole mocap-conformance suite over TLS, with a required client certificate.
"""

import argparse
import os
import pathlib
import re
import signal
import socket
import ssl
import subprocess
import sys
import tempfile
import time

PYTHON_CLIENT = None  # the mocap_client module, imported in main()
TOKEN = "tls-test-token"


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def openssl(*args, cwd):
    result = subprocess.run(["openssl", *args], cwd=cwd, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"openssl {' '.join(args)}: {result.stderr}")


class Pki:
    """Two CAs, a server certificate for localhost/127.0.0.1, and client certificates."""

    def __init__(self, folder: pathlib.Path):
        self.folder = folder
        self.ca = self.make_ca("ca", "mocapd test CA")
        self.other_ca = self.make_ca("other-ca", "another CA")
        self.server = self.issue("server", "localhost", "ca", san="DNS:localhost,IP:127.0.0.1")
        self.client = self.issue("client", "good client", "ca")
        self.stranger = self.issue("stranger", "stranger", "other-ca")
        self.expired = self.issue_expired("expired", "expired client")

    def path(self, name):
        return str(self.folder / name)

    def make_ca(self, name, subject):
        openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                "-nodes", "-keyout", f"{name}.key", "-out", f"{name}.pem", "-days", "2",
                "-subj", f"/CN={subject}", cwd=self.folder)
        return self.path(f"{name}.pem")

    def request(self, name, subject):
        openssl("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
                "-keyout", f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={subject}",
                cwd=self.folder)

    def issue(self, name, subject, ca, san=None):
        self.request(name, subject)
        extensions = self.folder / f"{name}.ext"
        extensions.write_text(f"subjectAltName={san}\n" if san else "basicConstraints=CA:FALSE\n")
        openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey", f"{ca}.key",
                "-CAcreateserial", "-out", f"{name}.pem", "-days", "2", "-extfile", str(extensions),
                cwd=self.folder)
        return self.path(f"{name}.pem"), self.path(f"{name}.key")

    def issue_expired(self, name, subject):
        # `openssl ca` takes explicit dates (OpenSSL 3.0 has no x509 -not_after): valid for one day
        # in 2020.
        self.request(name, subject)
        (self.folder / "index.txt").write_text("")
        (self.folder / "serial").write_text("1000\n")
        (self.folder / "ca.cnf").write_text(
            "[ca]\ndefault_ca = test\n[test]\ndatabase = index.txt\nnew_certs_dir = .\n"
            "serial = serial\ndefault_md = sha256\npolicy = any\n[any]\ncommonName = supplied\n")
        openssl("ca", "-batch", "-config", "ca.cnf", "-cert", "ca.pem", "-keyfile", "ca.key",
                "-in", f"{name}.csr", "-out", f"{name}.pem", "-notext",
                "-startdate", "20200101000000Z", "-enddate", "20200102000000Z", cwd=self.folder)
        return self.path(f"{name}.pem"), self.path(f"{name}.key")


class Mocapd:
    def __init__(self, binary, folder: pathlib.Path, config: str, extra=()):
        self.folder = folder
        self.config = folder / "mocapd.toml"
        self.config.write_text(config)
        self.log_path = folder / "mocapd.log"
        self.port_file = folder / "endpoints"
        if self.port_file.exists():
            self.port_file.unlink()
        self.log = open(self.log_path, "w")
        self.process = subprocess.Popen(
            [binary, "--config", str(self.config), "--port-file", str(self.port_file), *extra],
            stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 15
        while not self.port_file.exists():
            if self.process.poll() is not None:
                raise Failure(f"mocapd exited with {self.process.returncode}:\n{self.text()}")
            check(time.monotonic() < deadline, "mocapd wrote no port file within 15 s")
            time.sleep(0.02)
        self.endpoints = self.port_file.read_text().split()

    def endpoint(self, prefix):
        return next(e for e in self.endpoints if e.startswith(prefix))

    def text(self):
        return self.log_path.read_text(errors="replace")

    def wait_for_log(self, pattern, timeout=5.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if re.search(pattern, self.text()):
                return
            time.sleep(0.02)
        raise Failure(f"mocapd never logged /{pattern}/; log:\n{self.text()}")

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()
            status = self.process.wait(timeout=10)
            check(status == 0, f"mocapd exited with {status} on SIGTERM")
        self.log.close()


def run_mocapd_once(binary, folder, config, extra=(), user=None):
    """mocapd that is expected not to start: (exit status, output). `user`: a uid to run it as
    (with that gid, no other groups), when the test runs as root."""
    path = folder / "bad.toml"
    path.write_text(config)
    as_user = {} if user is None else dict(user=user, group=user, extra_groups=[])
    try:
        result = subprocess.run([binary, "--config", str(path), *extra], capture_output=True,
                                text=True, timeout=15, **as_user)
    except subprocess.TimeoutExpired:
        raise Failure(f"mocapd started with:\n{config}") from None
    return result.returncode, result.stdout + result.stderr


def tls_config(pki, listen, extra_tls="", extra_server=""):
    cert, key = pki.server
    return (f"[server]\nlisten = {listen}\n{extra_server}\n"
            f'[server.tls]\ncertificate = "{cert}"\nprivate_key = "{key}"\n{extra_tls}\n')


def mocapctl(args, binary, *rest):
    return subprocess.run([binary, *rest], capture_output=True, text=True, timeout=20)


def python_client(endpoint, **tls):
    return PYTHON_CLIENT.Client(endpoint, timeout=3.0, **tls)


def expect_refused(what, connect, client_says):
    """`connect` must fail; its error must match the regex `client_says`. Returns its text."""
    try:
        client = connect()
    except Exception as error:  # noqa: BLE001 - any refusal, its text is what is checked
        text = str(error)
        check(re.search(client_says, text), f"{what}: the client's error {text!r} lacks "
                                            f"/{client_says}/")
        return text
    try:
        # TLS 1.3 finishes the client's side before the server checks its certificate: the
        # refusal then arrives with the first answer.
        client.list_clips()
    except Exception as error:  # noqa: BLE001
        text = str(error)
        check(re.search(client_says, text), f"{what}: the client's error {text!r} lacks "
                                            f"/{client_says}/")
        return text
    raise Failure(f"{what}: the server served the client")


def s_client(port, ca, *extra):
    result = subprocess.run(
        ["openssl", "s_client", "-connect", f"127.0.0.1:{port}", "-CAfile", ca,
         "-verify_return_error", "-brief", *extra],
        input="", capture_output=True, text=True, timeout=10)
    return result.returncode, result.stdout + result.stderr


# ------------------------------------------------------------------------------------ scenarios

def scenario_clients(args, folder, pki):
    cert, key = pki.client
    daemon = Mocapd(args.mocapd, folder, tls_config(
        pki, f'["tls://127.0.0.1:0", "unix:{folder / "m.sock"}"]',
        f'client_ca = "{pki.ca}"\nrequire_client_cert = true\n'))
    try:
        tls = daemon.endpoint("tls://")
        port = int(tls.rsplit(":", 1)[1])
        good = dict(ca=pki.ca, cert=cert, key=key)
        # A session that must keep streaming through every refusal below.
        watcher = python_client(tls, **good)
        stream = watcher.subscribe("demo", rate_hz=50.0)
        next(stream)

        check(python_client(tls, **good).list_clips()[0]["name"] == "demo", "Python over TLS")
        result = mocapctl(args, args.mocapctl, "--server", tls, "--ca", pki.ca, "--cert", cert,
                          "--key", key, "list")
        check(result.returncode == 0 and "demo" in result.stdout, f"mocapctl tls://: {result}")
        result = mocapctl(args, args.mocapctl, "--server", f"localhost:{port}", "--tls", "--ca",
                          pki.ca, "--cert", cert, "--key", key, "stats")
        check(result.returncode == 0 and "tls.handshakes" in result.stdout,
              f"mocapctl --tls by host name: {result}")
        # The plain Unix listener beside it.
        unix = daemon.endpoint("unix:")
        check(python_client(unix).list_clips()[0]["name"] == "demo", "plain Unix listener")
        status, output = s_client(port, pki.ca, "-cert", cert, "-key", key)
        check(status == 0 and "Protocol version: TLSv1.3" in output,
              f"openssl s_client: status {status}:\n{output}")

        refusals = [
            ("no client certificate", lambda: python_client(tls, ca=pki.ca),
             "certificate required", r"TLS handshake with 127\.0\.0\.1 failed: .*peer did not "
                                     r"return a certificate"),
            ("a certificate from another CA",
             lambda: python_client(tls, ca=pki.ca, cert=pki.stranger[0], key=pki.stranger[1]),
             "unknown ca", r"TLS handshake with 127\.0\.0\.1 failed: certificate verify failed.*"
                           r"unable to get local issuer certificate"),
            ("an expired certificate",
             lambda: python_client(tls, ca=pki.ca, cert=pki.expired[0], key=pki.expired[1]),
             "certificate expired", r"TLS handshake with 127\.0\.0\.1 failed: certificate verify "
                                    r"failed.*certificate has expired"),
            ("a server certificate from an unknown CA",
             lambda: python_client(tls, ca=pki.other_ca, **{"cert": cert, "key": key}),
             # The server sends its CA with its certificate (OpenSSL builds the chain from
             # client_ca): a root the client does not trust.
             "TLS handshake with .* failed: (unable to get local issuer certificate|self-signed "
             "certificate in certificate chain)", r"alert unknown ca"),
            ("the wrong host name",
             lambda: python_client(tls, server_name="mocap.example", **good),
             "TLS handshake with .* failed: .*not valid for 'mocap.example'",
             r"alert bad certificate"),
        ]
        for what, connect, client_says, server_logs in refusals:
            expect_refused(what, connect, client_says)
            daemon.wait_for_log(server_logs)
            print(f"refused: {what}", flush=True)
        # The C++ client library (through mocapctl) says the same.
        result = mocapctl(args, args.mocapctl, "--server", tls, "--ca", pki.ca, "--cert", cert,
                          "--key", key, "--server-name", "mocap.example", "list")
        check(result.returncode == 1 and "hostname mismatch" in result.stderr
              and "not for mocap.example" in result.stderr, f"mocapctl wrong name: {result}")
        result = mocapctl(args, args.mocapctl, "--server", tls, "--ca", pki.ca, "list")
        check(result.returncode == 1 and "certificate required" in result.stderr,
              f"mocapctl without a certificate: {result}")
        result = mocapctl(args, args.mocapctl, "--server", tls, "--ca", pki.ca, "--cert",
                          pki.expired[0], "--key", pki.expired[1], "list")
        check(result.returncode == 1 and "certificate expired" in result.stderr,
              f"mocapctl with an expired certificate: {result}")
        result = mocapctl(args, args.mocapctl, "--server", tls, "--ca", pki.other_ca, "--cert",
                          cert, "--key", key, "list")
        check(result.returncode == 1 and re.search(
            "certificate verify failed: (unable to get local issuer certificate|self-signed "
            "certificate in certificate chain)", result.stderr), f"mocapctl with another CA: {result}")
        # A plain client on the TLS port is told nothing it could misread, and is logged.
        result = mocapctl(args, args.mocapctl, "--server", tls.removeprefix("tls://"), "list")
        check(result.returncode == 1, f"plain client on the TLS port: {result}")
        daemon.wait_for_log(r"failed: wrong version number.*\(a client without TLS\?\)")

        before = next(stream)["server_time_ns"]
        after = next(stream)["server_time_ns"]
        check(after > before, "the open session stopped streaming")
        check(watcher.list_clips()[0]["name"] == "demo", "the open session stopped answering")
        stats = watcher.stats()
        check(stats.get("tls.handshake_failures", 0) >= 6, f"STATS tls.*: {stats}")
    finally:
        daemon.stop()


def serial_of(port, ca):
    context = ssl.create_default_context(cafile=ca)
    with socket.create_connection(("127.0.0.1", port), timeout=5) as raw:
        with context.wrap_socket(raw, server_hostname="localhost") as tls:
            return tls.getpeercert()["serialNumber"]


def scenario_reload(args, folder, pki):
    daemon = Mocapd(args.mocapd, folder, tls_config(pki, '["tls://127.0.0.1:0"]'))
    try:
        tls = daemon.endpoint("tls://")
        port = int(tls.rsplit(":", 1)[1])
        first = serial_of(port, pki.ca)
        session = python_client(tls, ca=pki.ca)
        stream = session.subscribe("demo", rate_hz=50.0)
        next(stream)

        # A new certificate and key at the same paths, then SIGHUP.
        renewed_cert, renewed_key = pki.issue("renewed", "localhost", "ca",
                                              san="DNS:localhost,IP:127.0.0.1")
        os.replace(renewed_cert, pki.server[0])
        os.replace(renewed_key, pki.server[1])
        daemon.process.send_signal(signal.SIGHUP)
        daemon.wait_for_log(r"TLS certificate .* reloaded for new connections")
        second = serial_of(port, pki.ca)
        check(second != first, f"a new connection still sees certificate {first}")
        for _ in range(5):
            next(stream)
        check(session.list_clips()[0]["name"] == "demo", "the open session stopped answering")

        # A key that does not belong to the certificate: the reload fails, nothing changes.
        other_cert, other_key = pki.issue("mismatch", "localhost", "ca", san="DNS:localhost")
        os.replace(other_key, pki.server[1])
        daemon.process.send_signal(signal.SIGHUP)
        daemon.wait_for_log(r"TLS certificate reload failed, new connections keep the previous "
                            r"one: .*private_key: .*does not match the certificate")
        check(serial_of(port, pki.ca) == second, "a failed reload changed the certificate")
        next(stream)
        check(session.stats()["tls.certificate_reload_failures"] == 1, "STATS reload failures")

        # A matching key that other users may read: refused like at start-up, nothing changes;
        # once made 0600 the same files load.
        third_cert, third_key = pki.issue("third", "localhost", "ca",
                                          san="DNS:localhost,IP:127.0.0.1")
        os.replace(third_cert, pki.server[0])
        os.replace(third_key, pki.server[1])
        os.chmod(pki.server[1], 0o644)
        daemon.process.send_signal(signal.SIGHUP)
        daemon.wait_for_log(r"TLS certificate reload failed, new connections keep the previous "
                            r"one: .*private_key: .*server\.key: readable by other users "
                            r"\(mode 0644\)")
        check(serial_of(port, pki.ca) == second, "a reload with a 0644 key changed the certificate")
        next(stream)
        check(session.stats()["tls.certificate_reload_failures"] == 2, "STATS reload failures")
        os.chmod(pki.server[1], 0o600)
        daemon.process.send_signal(signal.SIGHUP)
        wait_for_count(daemon, r"TLS certificate .* reloaded for new connections", 2)
        check(serial_of(port, pki.ca) != second, "the 0600 key was not loaded on SIGHUP")
        check(session.list_clips()[0]["name"] == "demo", "the open session stopped answering")
    finally:
        daemon.stop()


def wait_for_count(daemon, pattern, count, timeout=5.0):
    deadline = time.monotonic() + timeout
    while len(re.findall(pattern, daemon.text())) < count:
        check(time.monotonic() < deadline, f"mocapd logged /{pattern}/ fewer than {count} times; "
                                           f"log:\n{daemon.text()}")
        time.sleep(0.02)


NOBODY = 65534  # a user other than root to run mocapd as, when the test runs as root


def key_copy(folder, pki, name, mode, owner=None):
    """The server's key copied to NAME with MODE (and OWNER's uid and gid, when given)."""
    path = folder / name
    path.write_bytes(pathlib.Path(pki.server[1]).read_bytes())
    os.chmod(path, mode)
    if owner is not None:
        os.chown(path, owner, owner)
    return path


def check_key_modes(args, folder, pki):
    """The private key rule (docs/server.md "Running on a network"): owned by the user mocapd runs
    as, 0600; owned by root, 0640 at most; anything other users may read is refused."""
    cert = pki.server[0]

    def config(key):
        return (f'[server]\nlisten = ["tls://127.0.0.1:0"]\n[server.tls]\n'
                f'certificate = "{cert}"\nprivate_key = "{key}"\n')

    hint = r"; make it 0600 for the user mocapd runs as \(\S+\), or 0640 root:\S+"
    refused = [(key_copy(folder, pki, "world.key", 0o644),
                r"bad\.toml:5:15: server\.tls\.private_key: \S*world\.key: readable by other "
                r"users \(mode 0644\)" + hint, None),
               (key_copy(folder, pki, "world-writable.key", 0o602),
                r"world-writable\.key: writable or executable by other users \(mode 0602\)" + hint,
                None)]
    if os.geteuid() == 0:
        # Group-readable and owned by the user mocapd runs as: mocapd runs as nobody for it, as
        # root owns the root:GROUP 0640 case that is allowed.
        os.chmod(folder, 0o755)
        refused.append((key_copy(folder, pki, "own-group.key", 0o640, owner=NOBODY),
                        r"own-group\.key: readable by its group, and owned by the user mocapd runs "
                        r"as, not root \(mode 0640\)" + hint, NOBODY))
        refused.append((key_copy(folder, pki, "foreign.key", 0o600, owner=NOBODY),
                        r"foreign\.key: owned by nobody, neither the user mocapd runs as nor root "
                        r"\(mode 0600\)" + hint, None))
        refused.append((key_copy(folder, pki, "root-group-writable.key", 0o660),
                        r"root-group-writable\.key: writable or executable by its group "
                        r"\(mode 0660\)" + hint, None))
    else:
        refused.append((key_copy(folder, pki, "own-group.key", 0o640),
                        r"own-group\.key: readable by its group, and owned by the user mocapd runs "
                        r"as, not root \(mode 0640\)" + hint, None))
        print("not root: the root-owned and foreign-owned key cases are not run", flush=True)
    for key, pattern, user in refused:
        status, output = run_mocapd_once(args.mocapd, folder, config(key), user=user)
        check(status == 2, f"mocapd exited with {status}, not 2, for key mode "
                           f"{os.stat(key).st_mode & 0o777:04o}:\n{output}")
        check(re.search(pattern, output), f"no /{pattern}/ in:\n{output}")
        print(f"refused at start: {key.name} {os.stat(key).st_mode & 0o777:04o}", flush=True)

    # openssl writes keys 0600 (the ones every other scenario uses), and the packaged layout is
    # root:mocapd 0640.
    accepted = [key_copy(folder, pki, "private.key", 0o600)]
    if os.geteuid() == 0:
        accepted.append(key_copy(folder, pki, "root-group.key", 0o640))
    for key in accepted:
        daemon = Mocapd(args.mocapd, folder, tls_config(pki, '["tls://127.0.0.1:0"]').replace(
            pki.server[1], str(key)))
        try:
            check(python_client(daemon.endpoint("tls://"), ca=pki.ca).list_clips(),
                  f"not served with a {os.stat(key).st_mode & 0o777:04o} key")
            print(f"accepted: {key.name} {os.stat(key).st_mode & 0o777:04o}", flush=True)
        finally:
            daemon.stop()


def scenario_startup(args, folder, pki):
    cert, key = pki.server
    garbage = folder / "garbage.pem"
    garbage.write_text("not a key\n")
    garbage.chmod(0o600)  # refused for its content, not for its mode
    bad = [
        (f'[server]\nlisten = ["tls://127.0.0.1:0"]\n[server.tls]\ncertificate = "{folder}/none.pem"'
         f'\nprivate_key = "{key}"\n', rf"bad\.toml:4:15: server\.tls\.certificate: {folder}/none\.pem:"
                                        r" no such file"),
        (f'[server]\nlisten = ["tls://127.0.0.1:0"]\n[server.tls]\ncertificate = "{cert}"\n'
         f'private_key = "{garbage}"\n', r"bad\.toml:5:15: server\.tls\.private_key: .*garbage\.pem:"
                                         r" not an unencrypted PEM private key"),
        (f'[server]\nlisten = ["tls://127.0.0.1:0"]\n[server.tls]\ncertificate = "{cert}"\n'
         f'private_key = "{pki.client[1]}"\n', r"server\.tls\.private_key: .*client\.key: does not "
                                                r"match the certificate .*server\.pem"),
        (f'[server]\nlisten = ["tls://127.0.0.1:0"]\n[server.tls]\ncertificate = "{cert}"\n'
         f'private_key = "{key}"\nmin_version = "1.1"\n',
         r"bad\.toml:6:15: server\.tls\.min_version: must be one of"),
        (f'[server]\nlisten = ["tls://127.0.0.1:0"]\n[server.tls]\ncertificate = "{cert}"\n'
         f'private_key = "{key}"\nclient_ca = "{folder}"\n',
         r"server\.tls\.client_ca: .*: not a regular file"),
        ('[server]\nlisten = ["tls://127.0.0.1:0"]\n',
         r"listen tls://127\.0\.0\.1:0: a tls:// listener needs a \[server\.tls\] table"),
        ('[server]\nlisten = ["0.0.0.0:0"]\n',
         r"listen 0\.0\.0\.0:\d+: other machines can reach this listener, and it has neither TLS "
         r"nor an auth token: .*server\.allow_insecure_remote = true"),
    ]
    for config, pattern in bad:
        status, output = run_mocapd_once(args.mocapd, folder, config)
        check(status == 2, f"mocapd exited with {status}, not 2, for:\n{config}\n{output}")
        check(re.search(pattern, output), f"no /{pattern}/ in:\n{output}")
        print(f"refused at start: {pattern[:60]}", flush=True)
    check_key_modes(args, folder, pki)

    # Off loopback with TLS, with a token, or with allow_insecure_remote (which warns) it starts.
    for config, extra, warned in [
        (tls_config(pki, '["tls://0.0.0.0:0"]'), [], False),
        ('[server]\nlisten = ["0.0.0.0:0"]\n', ["--auth-token", TOKEN], False),
        ('[server]\nlisten = ["0.0.0.0:0"]\nallow_insecure_remote = true\n', [], True),
    ]:
        daemon = Mocapd(args.mocapd, folder, config, extra)
        try:
            daemon.wait_for_log("listening on")
            text = daemon.text()
            check(("reachable from other machines in clear text" in text) == warned,
                  f"warning {'missing' if warned else 'unexpected'}:\n{text}")
        finally:
            daemon.stop()

    # The handshake timeout covers the TLS handshake: a TCP connection that never starts TLS is
    # closed after handshake_timeout_ms, logged with its peer.
    daemon = Mocapd(args.mocapd, folder, tls_config(pki, '["tls://127.0.0.1:0"]', "",
                                                    "handshake_timeout_ms = 400"))
    try:
        port = int(daemon.endpoint("tls://").rsplit(":", 1)[1])
        with socket.create_connection(("127.0.0.1", port), timeout=5) as silent:
            started = time.monotonic()
            silent.settimeout(5)
            check(silent.recv(1) == b"", "the server sent bytes to a silent client")
            took = time.monotonic() - started
            check(0.3 <= took <= 2.5, f"closed after {took:.2f} s, not ~0.4 s")
        daemon.wait_for_log(r"TLS handshake with 127\.0\.0\.1 not done within 400 ms; closing")
        check(python_client(daemon.endpoint("tls://"), ca=pki.ca).list_clips(), "served after")
    finally:
        daemon.stop()

    # A connection over the limit is refused as on a plain socket, inside TLS: the ERROR
    # resource_exhausted arrives after the TLS handshake.
    daemon = Mocapd(args.mocapd, folder, tls_config(pki, '["tls://127.0.0.1:0"]', "",
                                                    "max_connections = 1"))
    try:
        held = python_client(daemon.endpoint("tls://"), ca=pki.ca)
        expect_refused("a connection over max_connections",
                       lambda: python_client(daemon.endpoint("tls://"), ca=pki.ca),
                       r"resource_exhausted.*max_connections \(1\)")
        check(held.list_clips(), "the held session stopped answering")
    finally:
        daemon.stop()


def scenario_conformance(args, folder, pki):
    cert, key = pki.client
    daemon = Mocapd(args.mocapd, folder, tls_config(
        pki, '["tls://127.0.0.1:0"]', f'client_ca = "{pki.ca}"\nrequire_client_cert = true\n',
        f'auth_token = "{TOKEN}"'), ["--log-level", "warn"])
    try:
        command = [args.suite, "--token", TOKEN, "--ca", pki.ca, "--cert", cert, "--key", key,
                   daemon.endpoint("tls://")]
        print("$", " ".join(command), flush=True)
        result = subprocess.run(command, capture_output=True, text=True, timeout=120)
        print(result.stdout, end="", flush=True)
        check(result.returncode == 0, f"the conformance suite over TLS failed:\n{result.stderr}")
        check(re.search(r"^\d+ passed, 0 failed", result.stdout, re.M), "no summary line")
        check(daemon.process.poll() is None, "mocapd died during the suite")
    finally:
        daemon.stop()


SCENARIOS = {"clients": scenario_clients, "reload": scenario_reload, "startup": scenario_startup,
             "conformance": scenario_conformance}


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--mocapd", required=True)
    parser.add_argument("--mocapctl", required=True)
    parser.add_argument("--suite", required=True, help="mocap-conformance")
    parser.add_argument("--python-client", required=True, help="clients/python")
    parser.add_argument("--scenario", required=True, choices=sorted(SCENARIOS))
    args = parser.parse_args()
    sys.path.insert(0, args.python_client)
    global PYTHON_CLIENT
    import mocap_client  # noqa: PLC0415 - its folder comes from the command line
    PYTHON_CLIENT = mocap_client
    with tempfile.TemporaryDirectory(prefix="mocapd-tls-") as name:
        folder = pathlib.Path(name)
        pki = Pki(folder)
        try:
            SCENARIOS[args.scenario](args, folder, pki)
        except Failure as failure:
            log = folder / "mocapd.log"
            print(f"FAIL: {failure}")
            if log.exists():
                print("mocapd log:\n" + log.read_text(errors="replace"))
            return 1
    print(f"PASS {args.scenario}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
