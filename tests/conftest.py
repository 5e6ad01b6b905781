"""Shared pytest setup: the repository root on sys.path so ``vsgl_addon.core`` imports without
Blender, and the ``slow`` marker: tests marked slow (each over ~15 s on 2 cores) are skipped unless
``--run-slow`` is given, so the README's test command stays under 10 minutes; CI runs them in a step
of their own (``.ci/run``: ``--run-slow -m slow``)."""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true", help="also run the tests marked slow")


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: longer than ~15 s on 2 cores; run with --run-slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --run-slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
