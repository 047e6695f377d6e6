"""examples/tutorial.ipynb runs from top to bottom without an error, and is stored without outputs.

The notebook is executed by nbclient in a Jupyter kernel of the current Python ("python3" is ipykernel's own kernel
spec, which jupyter_client starts with ``sys.executable``: no kernel needs installing). The kernel inherits this
process's environment: the suite's LLVM -O0 flag (tests/conftest.py) and, through ``$QUADJAX_JAX_CACHE``, the suite's
compilation cache, so a warm cache skips most of the notebook's compilation. On an empty cache it takes about
2.5-4 minutes on two cores (most of it compiling the tiny training run, the episode runners and the rollout).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import jax
import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "tutorial.ipynb"
CELL_TIMEOUT_S = 600  # per cell: the training cell is the longest (about 1-2 minutes on an empty cache)


def test_tutorial_is_stored_without_outputs():
    nb = json.loads(NOTEBOOK.read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code, "the tutorial has no code cells"
    dirty = [i for i, c in enumerate(nb["cells"])
             if c["cell_type"] == "code" and (c["outputs"] or c["execution_count"] is not None)]
    assert not dirty, f"cells {dirty} of {NOTEBOOK.name} hold outputs: clear them before committing"


def test_tutorial_runs(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat", reason="needs the test extra: pip install -e '.[test]'")
    nbclient = pytest.importorskip("nbclient", reason="needs the test extra: pip install -e '.[test]'")
    pytest.importorskip("ipykernel", reason="needs the test extra: pip install -e '.[test]'")

    cache = jax.config.jax_compilation_cache_dir  # set by tests/conftest.py
    if cache:
        monkeypatch.setenv("QUADJAX_JAX_CACHE", str(cache))
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # the notebook's run directory (tempfile.mkdtemp) lands here

    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        allow_errors=False,
        resources={"metadata": {"path": str(NOTEBOOK.parent)}},  # run from examples/, as Jupyter would
    )
    t0 = time.perf_counter()
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as err:  # names the cell, the error and its traceback
        pytest.fail(f"{NOTEBOOK.name} failed after {time.perf_counter() - t0:.0f} s:\n{err}", pytrace=False)

    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    figures = [o for o in outputs if o.output_type == "display_data" and "image/png" in o.get("data", {})]
    assert len(figures) >= 2, f"expected the flight's figures, got {len(figures)} image(s)"
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "status 0" in text and "shipped default" in text, text[-2000:]
