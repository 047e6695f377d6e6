"""The swarm suite's runner, its summary and its trace figure, on a tiny swarm."""

from __future__ import annotations

import jax
import numpy as np
import pytest

import quadjax.swarm as qswarm
from quadjax.evaluation import swarm as es
from quadjax.evaluation.episodes import zero_policy


@pytest.fixture(scope="module")
def head_on():
    """Two agents 8 m apart on a swap, flying the controller alone: they meet in the middle."""
    return qswarm.make("swap", num_agents=2, radius_m=4.0, time_limit_s=6.0)


def test_controller_alone_collides_head_on(head_on):
    run = es.make_swarm_runner(head_on, zero_policy, 3)
    out = jax.device_get(run(jax.random.PRNGKey(0), head_on.default_params))
    assert out["success"].shape == (3, 2)
    row = es.summarize(out, "swap-2")
    assert row["agent_collision_rate"] == 1.0 and row["success_rate"] == 0.0 and row["deadlock_rate"] == 0.0
    sep = float(head_on.default_params.separation_m)
    assert row["min_distance_mean_m"] <= sep and row["min_distance_p5_m"] <= sep


def test_summary_counts_deadlocks():
    out = {"success": np.array([[True, False]]), "agent_collision": np.array([[False, False]]),
           "sphere_collision": np.array([[False, False]]), "diverged": np.array([[False, False]]),
           "timeout": np.array([[False, True]]), "progression": np.array([[1.0, 0.5]]),
           "ape_m": np.array([[1.0, 3.0]]), "min_distance_m": np.array([4.0])}
    row = es.summarize(out, "x")
    assert row["success_rate"] == 0.5 and row["deadlock_rate"] == 0.5 and row["ape_m"] == 2.0


def test_trace_figure(head_on, tmp_path):
    tr = es.swarm_rollout(head_on, zero_policy, jax.random.PRNGKey(0), num_steps=40)
    assert tr["positions"].shape == (41, 2, 3) and tr["agent_collision"].all()
    path = es.plot_traces({"zero": tr}, tmp_path / "t.png", title="t")
    assert path.stat().st_size > 1000
    from PIL import Image  # matplotlib's own dependency

    ended = int(np.max(np.nonzero(tr["flying"].any(axis=1))[0])) + 1  # both end in the head-on collision
    gif = es.animate_traces(tr, tmp_path / "t.gif", title="t", every=2)
    with Image.open(gif) as im:  # one frame per 2 steps up to 5 steps past the last agent's end
        assert im.format == "GIF" and im.n_frames == len(range(0, min(40, ended + 5) + 1, 2))


def test_suite_rows_are_the_named_ones():
    assert list(es.ROWS) == ["swap-8", "swap-16", "swap-32", "swap-8-spheres", "crossing-8"]
    from quadjax.cli.evaluate import SUITES

    assert SUITES["swarm"] == tuple(es.ROWS)
