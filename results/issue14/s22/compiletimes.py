"""pytest plugin (issue 14, session 22): per test, the seconds JAX spent tracing, lowering and XLA-compiling (its
debug log) and the test's wall time, written to $COMPILETIMES_JSON (default compiletimes.json):

    PYTHONPATH=results/issue14/s22 QUADJAX_JAX_CACHE=$(mktemp -d) COMPILETIMES_JSON=/tmp/ct.json \
        python -m pytest -p no:warnings -p compiletimes

Only this process's compilations are seen (train.py / evaluate.py subprocesses count in the wall time only).
"""
import collections
import json
import logging
import os
import re
import time

import pytest

PAT = {
    "trace": re.compile(r"Finished tracing .* for jit in ([0-9.e-]+) sec"),
    "lower": re.compile(r"Finished jaxpr to MLIR module conversion .* in ([0-9.e-]+) sec"),
    "compile": re.compile(r"Finished XLA compilation of .* in ([0-9.e-]+) sec"),
}
current = {"test": None}
acc = collections.defaultdict(lambda: collections.defaultdict(float))


class _Handler(logging.Handler):
    def emit(self, record):
        msg = record.getMessage()
        for kind, pattern in PAT.items():
            m = pattern.search(msg)
            if m and current["test"]:
                acc[current["test"]][kind] += float(m.group(1))


LOGGERS = ("jax._src.dispatch", "jax._src.interpreters.pxla", "jax._src.compiler", "jax._src.pjit")


def attach(handler: logging.Handler, names=LOGGERS) -> None:
    """Send JAX's debug log of tracing, lowering and compilation to ``handler``."""
    handler.setLevel(logging.DEBUG)
    for name in names:
        logger = logging.getLogger(name)
        logger.setLevel(logging.DEBUG)
        logger.addHandler(handler)


def pytest_configure(config):
    attach(_Handler())


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    current["test"] = item.nodeid
    t0 = time.perf_counter()
    yield
    acc[item.nodeid]["total"] += time.perf_counter() - t0
    current["test"] = None


def pytest_unconfigure(config):
    with open(os.environ.get("COMPILETIMES_JSON", "compiletimes.json"), "w") as f:
        json.dump(acc, f, indent=1)
