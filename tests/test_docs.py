"""The documentation site builds with ``mkdocs build --strict`` (no broken link, no missing page or API object).

The `test` extra pulls in the `docs` extra (mkdocs, mkdocs-material, mkdocstrings), so the README's one test command
covers the site; the test is skipped only where mkdocs is not installed. About 10-15 s on two cores.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(importlib.util.find_spec("mkdocs") is None,
                    reason="mkdocs is not installed: pip install -e '.[docs]' (the test extra includes it)")
def test_docs_build_strict(tmp_path):
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}  # mkdocs-material's banner about its successor
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(REPO_ROOT / "mkdocs.yml"),
         "--site-dir", str(site)],
        cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, f"mkdocs build --strict failed (exit {proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    assert (site / "index.html").exists()
    assert (site / "reference" / "env" / "index.html").exists(), sorted(p.name for p in site.iterdir())
