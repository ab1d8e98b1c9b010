#!/usr/bin/env python3
"""Runs the Python client's unittest suite: run_tests.py [--mocapd PATH] [unittest args...].

--mocapd (or the MOCAPD environment variable) names a server binary for the live tests;
without it they are skipped."""

import argparse
import os
import pathlib
import sys
import unittest

here = pathlib.Path(__file__).resolve().parent
parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--mocapd", help="path to the mocapd binary for the live tests")
args, rest = parser.parse_known_args()
if args.mocapd:
    os.environ["MOCAPD"] = args.mocapd
sys.path.insert(0, str(here))
unittest.main(module=None, argv=[sys.argv[0], "discover", "-s", str(here / "tests"), "-t",
                                 str(here), *rest])
