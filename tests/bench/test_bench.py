"""The benchmark command (``python -m quadjax.bench``): JSON output with the device, bad sizes rejected."""

from __future__ import annotations

import json

import pytest

from quadjax import bench


def test_bench_sim_prints_one_json_object(capsys):
    assert bench.main(["sim", "--num-envs", "2", "--agent-steps", "2", "--scenario", "beginner", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["num_envs"] == 2 and result["scenario"] == "beginner"
    assert result["sim_steps_per_s"] == pytest.approx(10 * result["agent_steps_per_s"])
    assert result["sim_steps_per_s"] > 0 and result["device"].startswith("1 x ")
    assert result["cpus"] >= 1 and result["load_before"] >= 0.0 and result["load_after"] >= 0.0
    assert result["cpu"] is None or result["cpu"].endswith(("avx512f", "avx2", "avx", "sse4_2", "baseline"))


def test_bench_sim_takes_the_controller_kind(capsys):
    argv = ["sim", "--num-envs", "2", "--agent-steps", "2", "--scenario", "beginner", "--controller", "dob", "--json"]
    assert bench.main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["controller"] == "dob" and result["sim_steps_per_s"] > 0


@pytest.mark.parametrize(
    "argv, message",
    [
        (["sim", "--controller", "pid"], "--controller pid: allowed thesis, dob"),
        (["sim", "--num-envs", "0"], "--num-envs 0: must be >= 1"),
        (["train", "--num-seeds", "0"], "--num-seeds 0: must be >= 1"),
        (["train", "--devices", "0"], "--devices 0: must be >= 1"),
    ],
)
def test_bench_rejects_bad_sizes_before_compiling(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        bench.main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
