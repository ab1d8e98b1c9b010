"""Access to protocol/vectors/*.json (MOCAP_PROTOCOL_VECTORS_DIR overrides the location)."""

import json
import os
import pathlib

from mocap_client import wire

_DEFAULT_DIR = pathlib.Path(__file__).resolve().parents[3] / "protocol" / "vectors"


def vectors_dir():
    return pathlib.Path(os.environ.get("MOCAP_PROTOCOL_VECTORS_DIR") or _DEFAULT_DIR)


def load(name):
    with open(vectors_dir() / name, encoding="utf-8") as file:
        return json.load(file)["vectors"]


def load_document(name):
    with open(vectors_dir() / name, encoding="utf-8") as file:
        return json.load(file)


def version_of(vector):
    """The layout a vector is in: its own "version" when older than the newest (SPEC.md 8)."""
    return vector.get("version", wire.PROTOCOL_VERSION)


def normalized(fields):
    """Vector JSON spells infinite DOF limits "inf"/"-inf"; the codec uses floats."""
    if isinstance(fields, dict):
        return {key: normalized(value) for key, value in fields.items()}
    if isinstance(fields, list):
        return [normalized(value) for value in fields]
    if fields in ("inf", "-inf"):
        return float(fields)
    return fields
