#!/usr/bin/env python3
"""The Python client as a package (clients/python/pyproject.toml): pip-installed with
`--no-build-isolation --no-index` (nothing downloaded) into a venv of the system Python, then
checked from a folder outside the repository: the installed mocap_client is the one imported,
its version is the project version, py.typed (PEP 561) is installed, every function and module
constant carries annotations that resolve, the client's offline tests (test_offline,
test_vectors, on protocol/vectors) pass against it, and, when mypy is installed, `mypy --strict`
accepts the package and a typed program that uses it."""

import argparse
import ast
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from packaging_support import SKIP, run  # noqa: E402

# Debian 12's interpreter, the one `apt-get install python3-...` serves; the build's own
# Python3 (which runs this script) may be another.
SYSTEM_PYTHON = pathlib.Path("/usr/bin/python3")
OFFLINE_TESTS = ("tests.test_offline", "tests.test_vectors")

ARGS = None
WORK = None     # tempfile.TemporaryDirectory holding the venv, the sources and the run folder
VENV_PYTHON = None
OUTSIDE = None  # the folder (outside the repository) every check runs in
ENV = None
INSTALLED = None  # what PROBE reported

# Run by the venv's Python in OUTSIDE: where mocap_client came from and what pip recorded.
PROBE = """
import importlib.metadata, json, sys
import mocap_client
dist = importlib.metadata.distribution("mocap-client")
print(json.dumps({
    "file": mocap_client.__file__, "prefix": sys.prefix, "version": mocap_client.__version__,
    "metadata_version": dist.version, "record": [str(f) for f in dist.files or []],
}))
"""

# typing.get_type_hints on every module, class, function, method and property of the installed
# package: an annotation naming something that does not exist fails here even without mypy.
RESOLVE_HINTS = """
import importlib, inspect, pkgutil, sys, typing
import mocap_client
resolved = 0
for info in pkgutil.iter_modules(mocap_client.__path__):
    module = importlib.import_module(f"mocap_client.{info.name}")
    typing.get_type_hints(module)
    for value in vars(module).values():
        if getattr(value, "__module__", None) != module.__name__:
            continue
        members = vars(value).values() if inspect.isclass(value) else [value]
        for member in members:
            function = member.fget if isinstance(member, property) else member
            function = getattr(function, "__func__", function)  # staticmethod, classmethod
            if inspect.isfunction(function):
                typing.get_type_hints(function)
                resolved += 1
print(resolved)
"""

# Checks that the requested interpreter imports the installed package, then runs the tests.
RUN_TESTS = """
import sys, unittest
import mocap_client
if not mocap_client.__file__.startswith(sys.prefix + "/"):
    sys.exit(f"mocap_client came from {mocap_client.__file__}, not from the venv {sys.prefix}")
unittest.main(module=None, argv=["unittest", "-v", *sys.argv[1:]])
"""

# A program typed against the installed package: mypy reads the package's annotations only
# when py.typed is installed, and a wrong annotation shows up as an error here.
TYPED_CONSUMER = '''
import mocap_client
from mocap_client import Client, Endpoint, ParseResult, codec, parse_endpoint, parse_frame, wire

endpoint: Endpoint = parse_endpoint(mocap_client.DEFAULT_SERVER)
port: int = endpoint.port
frame: bytes = codec.encode_frame("LIST_CLIPS", 1, {})
result: ParseResult = parse_frame(frame)
fields: dict[str, object] = result.message.fields if result.message is not None else {}
version: str = mocap_client.__version__
protocol_version: int = wire.PROTOCOL_VERSION


def clip_names(client: Client) -> list[str]:
    return [str(clip["name"]) for clip in client.list_clips()]


def first_values(client: Client) -> list[float]:
    subscription = client.subscribe("demo", rate_hz=30.0, bones=[0])
    values: list[float] = next(subscription)["values"]
    subscription.unsubscribe()
    return values
'''


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--source-dir", type=pathlib.Path, required=True)
    parser.add_argument("--version", required=True, help="project() VERSION of the build")
    args, unittest_args = parser.parse_known_args()
    return args, [sys.argv[0]] + unittest_args


def clean_environment():
    """The caller's environment without what would point Python or pip elsewhere."""
    env = {key: value for key, value in os.environ.items()
           if key not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV")
           and not key.startswith("PIP_")}
    env.update(PYTHONNOUSERSITE="1", PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1")
    return env


def setUpModule():
    global WORK, VENV_PYTHON, OUTSIDE, ENV, INSTALLED
    ENV = clean_environment()
    WORK = tempfile.TemporaryDirectory(prefix="mocap-python-package-test-")
    work = pathlib.Path(WORK.name)
    # setuptools builds inside the folder it is given (build/, *.egg-info), and a stale
    # build/lib there would end up in the wheel: install a clean copy of clients/python.
    source = work / "source"
    shutil.copytree(ARGS.source_dir / "clients" / "python", source,
                    ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    # --system-site-packages: setuptools before 70.1 (Debian 12 has 66) builds wheels with the
    # separate `wheel` package, which a venv does not get; Debian's python3-wheel provides it.
    venv = work / "venv"
    run([SYSTEM_PYTHON, "-m", "venv", "--system-site-packages", venv], env=ENV)
    VENV_PYTHON = venv / "bin" / "python"
    run([VENV_PYTHON, "-m", "pip", "install", "--no-build-isolation", "--no-index", source],
        env=ENV)
    OUTSIDE = work / "outside"
    shutil.copytree(ARGS.source_dir / "clients" / "python" / "tests", OUTSIDE / "tests",
                    ignore=shutil.ignore_patterns("__pycache__"))
    INSTALLED = json.loads(run([VENV_PYTHON, "-c", PROBE], cwd=OUTSIDE, env=ENV))


def tearDownModule():
    WORK.cleanup()


def installed_package_dir():
    return pathlib.Path(INSTALLED["file"]).parent


class InstalledPackage(unittest.TestCase):
    def test_imported_from_the_venv_not_the_source_tree(self):
        package = installed_package_dir()
        self.assertTrue(package.is_relative_to(pathlib.Path(INSTALLED["prefix"])), package)
        self.assertEqual(package.parent.name, "site-packages", package)
        self.assertFalse(package.resolve().is_relative_to(ARGS.source_dir.resolve()), package)

    def test_version_is_the_project_version(self):
        self.assertEqual(INSTALLED["version"], ARGS.version,
                         "mocap_client.__version__ (clients/python/mocap_client/__init__.py) "
                         "differs from project() VERSION in the top-level CMakeLists.txt")
        self.assertEqual(INSTALLED["metadata_version"], ARGS.version)

    def test_py_typed_is_installed(self):
        self.assertIn("mocap_client/py.typed", INSTALLED["record"],
                      "py.typed is not in the installed files (pyproject.toml package-data)")
        self.assertTrue((installed_package_dir() / "py.typed").is_file())

    def test_every_function_and_module_constant_is_annotated(self):
        unannotated = []
        sources = sorted(installed_package_dir().glob("*.py"))
        self.assertGreater(len(sources), 1, sources)
        for source in sources:
            tree = ast.parse(source.read_text(), filename=str(source))
            for node in tree.body:
                if isinstance(node, ast.Assign):  # an AnnAssign is what is wanted
                    unannotated.append(f"{source.name}:{node.lineno}: module-level assignment")
            for node in ast.walk(tree):
                if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    continue
                arguments = node.args
                parameters = [*arguments.posonlyargs, *arguments.args, *arguments.kwonlyargs,
                              *(a for a in (arguments.vararg, arguments.kwarg) if a)]
                missing = [p.arg for p in parameters
                           if p.annotation is None and p.arg not in ("self", "cls")]
                where = f"{source.name}:{node.lineno}: {node.name}"
                if missing:
                    unannotated.append(f"{where}({', '.join(missing)})")
                if node.returns is None:
                    unannotated.append(f"{where} return type")
        self.assertEqual(unannotated, [])
        resolved = int(run([VENV_PYTHON, "-c", RESOLVE_HINTS], cwd=OUTSIDE, env=ENV))
        self.assertGreater(resolved, 100)  # the package has about 150 functions and methods


class OfflineTests(unittest.TestCase):
    def test_pass_against_the_installed_package(self):
        env = dict(ENV, MOCAP_PROTOCOL_VECTORS_DIR=str(ARGS.source_dir / "protocol" / "vectors"))
        result = subprocess.run([VENV_PYTHON, "-c", RUN_TESTS, *OFFLINE_TESTS], cwd=OUTSIDE,
                                env=env, capture_output=True, text=True, timeout=240)
        print(result.stderr, file=sys.stderr)
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        ran = re.search(r"^Ran (\d+) tests?", result.stderr, re.MULTILINE)
        self.assertIsNotNone(ran, result.stderr)
        self.assertGreaterEqual(int(ran.group(1)), 5, result.stderr)
        self.assertNotIn("skipped", result.stderr)


def mypy_command():
    """`PYTHON -m mypy` for the first interpreter that has mypy: the venv (which sees Debian's
    python3-mypy), then the one running this test; None when neither has it."""
    for python in (VENV_PYTHON, sys.executable):
        probe = subprocess.run([python, "-m", "mypy", "--version"], capture_output=True,
                               env=ENV, cwd=OUTSIDE)
        if probe.returncode == 0:
            return [python, "-m", "mypy"]
    return None


class StrictTyping(unittest.TestCase):
    def test_mypy_strict_accepts_the_package_and_a_typed_user(self):
        mypy = mypy_command()
        if mypy is None:
            self.skipTest("mypy is not installed (python3 -m mypy fails): the mypy --strict "
                          "check did not run (Debian: python3-mypy)")
        consumer = OUTSIDE / "typed_consumer.py"
        consumer.write_text(TYPED_CONSUMER)
        # --no-silence-site-packages: mypy otherwise hides errors inside installed packages.
        common = [*mypy, "--strict", "--no-silence-site-packages",
                  "--python-executable", VENV_PYTHON,
                  "--cache-dir", pathlib.Path(WORK.name) / "mypy-cache"]
        for target in (["-p", "mocap_client"], [consumer]):
            with self.subTest(target=str(target[-1])):
                print(run([*common, *target], cwd=OUTSIDE, env=ENV), file=sys.stderr)


def skip_reason():
    """Why this machine cannot run the test (a missing Debian package), or None."""
    if not SYSTEM_PYTHON.is_file():
        return f"{SYSTEM_PYTHON} does not exist (Debian package python3)"
    needs = {"ensurepip": "python3-venv", "setuptools": "python3-setuptools",
             "wheel": "python3-wheel"}
    for module, package in needs.items():
        probe = subprocess.run([SYSTEM_PYTHON, "-c", f"import {module}"], capture_output=True,
                               env=clean_environment())
        if probe.returncode != 0:
            return (f"{SYSTEM_PYTHON} has no {module} module: {package} is not installed "
                    "(scripts/install-deps.sh installs it)")
    return None


if __name__ == "__main__":
    ARGS, argv = parse_args()
    reason = skip_reason()
    if reason is not None:
        print(f"SKIP: {reason}")
        sys.exit(SKIP)
    unittest.main(argv=argv, verbosity=2)
