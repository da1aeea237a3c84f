"""Shared helpers of the Python tests: the source tree, and the `mbkin` command of the same build
(MBKIN_CLI, set by CTest) as the C++ side of the comparisons."""
import csv
import os
import subprocess

import numpy as np
import pytest

SOURCE = os.environ.get("MBKIN_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def model(name):
    """The path of models/NAME or tests/model/data/NAME."""
    for folder in ("models", os.path.join("tests", "model", "data")):
        p = os.path.join(SOURCE, folder, name)
        if os.path.exists(p):
            return p
    raise FileNotFoundError(name)


@pytest.fixture
def cli():
    """Runs the mbkin command: cli(args...) -> CompletedProcess (text)."""
    exe = os.environ.get("MBKIN_CLI")
    if not exe or not os.path.exists(exe):
        pytest.fail("MBKIN_CLI does not name the mbkin command of this build (ctest sets it; build target mbkin_cli)")

    def run(*args):
        return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=120)

    return run


def read_csv(path):
    """A CSV table of `mbkin simulate` or `sweep`: (header, rows as lists of strings)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def numbers(rows, first, last=None):
    """Columns [first, last) of the rows as a float array ('' as NaN)."""
    return np.array([[float(x) if x != "" else np.nan for x in r[first:last]] for r in rows])
