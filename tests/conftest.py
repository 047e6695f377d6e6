"""Shared test setup: JAX persistent compilation cache and common fixtures.

float32 stays the default (as in production); no test enables x64 globally.
"""

from __future__ import annotations

import json
import os
import pathlib

# Compilation is most of the suite's time on a fresh clone (CI), and much of an XLA:CPU compilation is code
# generation. The suite therefore compiles with LLVM's -O0 backend and XLA:CPU's classic elemental emitters instead
# of its MLIR fusion emitters (one env step of the "train" mixture: 8.4 s to compile by default, 4.2 s with both
# flags, on the development machine; docs/performance.md). XLA's own optimisation of the program (fusion,
# simplification) is the same as in production; the code runs slower, but the tests' programs are small. The
# numbers are IEEE float32 either way; the instructions chosen (fused multiply-adds among them) may round
# differently, as a different CPU does, which the tests' tolerances are written for. Subprocesses (train.py,
# evaluate.py) inherit the flags. QUADJAX_TEST_BACKEND_OPT=default tests with the production compiler settings.
TEST_XLA_FLAGS = {"xla_backend_optimization_level": "0", "xla_cpu_use_fusion_emitters": "false"}
if os.environ.get("QUADJAX_TEST_BACKEND_OPT") != "default":
    _flags = os.environ.get("XLA_FLAGS", "")
    _added = [f"--{name}={value}" for name, value in TEST_XLA_FLAGS.items() if name not in _flags]
    os.environ["XLA_FLAGS"] = " ".join([_flags, *_added]).strip()

import jax  # noqa: E402
import pytest  # noqa: E402

REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]
# The original implementation's reference values (copied from ../shared/spec/vectors so the suite never
# depends on a checkout layout).
SPEC_VECTORS = REPO_ROOT / "tests" / "data" / "vectors"

# Persistent compilation cache: a second run of the suite skips most XLA compilation. $QUADJAX_JAX_CACHE (what
# train.py and evaluate.py read too) points it elsewhere, e.g. at an empty directory to time a fresh clone.
jax.config.update("jax_compilation_cache_dir", os.environ.get("QUADJAX_JAX_CACHE") or str(REPO_ROOT / ".jax_cache"))
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)

from quadjax.sim.params import ControllerGains, QuadParams  # noqa: E402


def slow_enabled(config: pytest.Config) -> bool:
    """``slow`` tests run with ``pytest -m slow`` or ``QUADJAX_RUN_SLOW=1``; the default suite (CI) skips them."""
    expr = config.getoption("markexpr") or ""
    return os.environ.get("QUADJAX_RUN_SLOW") == "1" or ("slow" in expr and "not slow" not in expr)


#: The test files that take longest on an empty compilation cache (`pytest --durations`), longest first. They are
#: collected first, and pytest-xdist (``--dist loadfile --no-loadscope-reorder`` in pyproject.toml: whole files, in
#: collection order, instead of ordered by their number of tests) starts them first, so that the short files fill
#: the workers' remaining time instead of one long file running alone at the end.
LONGEST_FIRST = (
    "training/test_train.py",
    "training/test_scaling.py",
    "env/test_env.py",
    "agents/test_baselines.py",
    "evaluation/test_evaluate_cli.py",
    "worlds/test_perturb.py",
    "env/test_observation_options.py",
    "test_tutorial.py",
    "training/test_ppo.py",
    "evaluation/test_regression.py",
    "swarm/test_swarm_env.py",
    "swarm/test_training.py",
    "export/test_export.py",
    "swarm/test_swarm_interfaces.py",
    "env/test_gym.py",
    "agents/test_networks.py",
    "bench/test_bench.py",
    "worlds/test_scenarios.py",
    "evaluation/test_evaluation.py",
    "env/test_controller_kind.py",
    "runtime/test_cond.py",
    "env/test_spherical.py",
    "swarm/test_swarm_evaluation.py",
    "test_docs.py",
    "env/test_reward.py",
    "sim/test_controller.py",
)


def _file_rank(item: pytest.Item) -> int:
    name = item.path.relative_to(REPO_ROOT / "tests").as_posix() if item.path.is_relative_to(REPO_ROOT / "tests") \
        else item.path.name
    return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    items.sort(key=_file_rank)  # stable: each file's tests keep their order
    if slow_enabled(config):
        return
    skip = pytest.mark.skip(reason="slow: run with `pytest -m slow` or QUADJAX_RUN_SLOW=1")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


def load_vectors(name: str) -> dict:
    """A reference-vector file of the original implementation (tests/data/vectors)."""
    path = SPEC_VECTORS / name
    assert path.exists(), f"reference vectors {path} missing"
    with path.open() as f:
        return json.load(f)


@pytest.fixture(scope="session")
def quad() -> QuadParams:
    """Thesis Table 3.1 parameters."""
    return QuadParams.create()


@pytest.fixture(scope="session")
def gains() -> ControllerGains:
    """Thesis Table 3.2 gains."""
    return ControllerGains.create()


@pytest.fixture(scope="session")
def qpmi_vectors() -> dict:
    return load_vectors("qpmi.json")


@pytest.fixture(scope="session")
def controller_vectors() -> dict:
    return load_vectors("controller.json")


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory) -> pathlib.Path:
    """One ``train.py --config configs/smoke.yaml --logger tensorboard`` run (3 updates), trained once per session
    and shared, read-only, by the tests that need a freshly trained run directory: test_export (ONNX / NumPy
    export, TensorBoard events against metrics.jsonl) and test_train (the run directory train.py writes, the
    reference of the bit-identical resume)."""
    from train_support import SMOKE, train_script

    run = tmp_path_factory.mktemp("smoke") / "smoke"
    assert train_script.main(["--config", str(SMOKE), "--logger", "tensorboard", "--out", str(run)]) == 0
    return run
