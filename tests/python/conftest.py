"""Shared fixtures: the armsim command and the example plug-in of the same build (CTest passes
their paths; PYTHONPATH points at build/python)."""
import os
import shlex
import subprocess

import pytest


@pytest.fixture(scope="session")
def armsim_binary():
    return os.environ["ARMSIM_BINARY"]


@pytest.fixture(scope="session")
def example_plugin():
    return os.environ["ARMSIM_EXAMPLE_PLUGIN"]


@pytest.fixture
def cli(armsim_binary):
    """Runs the armsim command; returns (exit code, stdout, stderr)."""

    def run(args):
        p = subprocess.run([armsim_binary] + shlex.split(args), capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    return run
