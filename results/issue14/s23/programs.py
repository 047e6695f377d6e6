"""pytest plugin (issue 14, session 23): every XLA compilation of the test process, with the program's name, its
seconds and the test that ran it, plus the persistent-cache hits, written to $PROGRAMS_JSON (default
programs.json) -- an inventory of the suite's distinct programs:

    PYTHONPATH=results/issue14/s23 QUADJAX_JAX_CACHE=$(mktemp -d) PROGRAMS_JSON=/tmp/programs.json \
        python -m pytest -p no:warnings -p programs

Subprocesses (train.py, evaluate.py) are not seen.
"""
import json
import logging
import os
import re
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "s22"))
from compiletimes import LOGGERS, attach  # noqa: E402  (session 22's plugin: its logger wiring)

COMPILE = re.compile(r"Finished XLA compilation of (.*) in ([0-9.e-]+) sec")
HIT = re.compile(r"[Pp]ersistent compilation cache hit for '([^']*)'")
current = {"test": None}
events: list = []
walls: dict = {}


class _Handler(logging.Handler):
    def emit(self, record):
        msg = record.getMessage()
        m = COMPILE.search(msg)
        if m:
            events.append({"test": current["test"], "kind": "compile", "name": m.group(1), "s": float(m.group(2))})
            return
        m = HIT.search(msg)
        if m:
            events.append({"test": current["test"], "kind": "hit", "name": m.group(1), "s": 0.0})


def pytest_configure(config):
    attach(_Handler(), (*LOGGERS, "jax._src.compilation_cache"))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    current["test"], t0 = item.nodeid, time.perf_counter()
    yield
    walls[item.nodeid], current["test"] = time.perf_counter() - t0, None


def pytest_unconfigure(config):
    with open(os.environ.get("PROGRAMS_JSON", "programs.json"), "w") as f:
        json.dump({"events": events, "walls": walls}, f, indent=0)
