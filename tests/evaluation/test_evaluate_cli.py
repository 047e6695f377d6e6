"""evaluate.py end to end on a short custom world: table, JSON and figures; bad inputs rejected."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image

from quadjax.cli import evaluate

SHORT_WORLD = {
    "waypoints": [[0, 0, 0], [12, 0.5, 0], [24, 0, 0]],
    "obstacles": [{"center": [12, 9, 0], "radius": 3}],
    "start_noise_m": 1,
}


@pytest.fixture(scope="module")
def world_file(tmp_path_factory) -> Path:
    f = tmp_path_factory.mktemp("worlds") / "short.json"
    f.write_text(json.dumps(SHORT_WORLD))
    return f


def test_custom_suite_writes_json_table_and_figures(world_file, tmp_path, capsys):
    out = tmp_path / "r.json"
    figs = tmp_path / "figs"
    rc = evaluate.main(
        ["--suite", "custom", "--scenario-file", str(world_file), "--policy", "zero", "--episodes", "3",
         "--json", str(out), "--plots", str(figs)]
    )
    assert rc == 0
    printed = capsys.readouterr().out
    assert "| short | 3 |" in printed and "success" in printed
    data = json.loads(out.read_text())
    assert data["policy"].startswith("controller")
    (row,) = data["rows"]
    for k in ("scenario", "episodes", "success_rate", "collision_rate", "timeout_rate", "progression", "ape_m"):
        assert k in row
    assert row["episodes"] == 3 and row["scenario"] == "short"
    # The controller flies this straight world without touching the sphere 9 m off the path.
    assert row["success_rate"] == 1.0 and row["collision_rate"] == 0.0
    assert 0.0 <= row["ape_m"] < 0.5 and row["progression"] > 0.9
    for name in ("short_3d.png", "short_top.png"):
        with Image.open(figs / name) as im:
            assert im.format == "PNG" and im.size[0] > 300 and im.size[1] > 300
    with Image.open(figs / "short_flight.gif") as im:
        assert im.format == "GIF" and im.n_frames > 5


@pytest.mark.parametrize(
    "content, message",
    [
        ({"obstacles": []}, "missing key 'waypoints'"),
        ({"waypoints": [[0, 0, 0], [1, 0, 0]]}, "at least 3 waypoints"),
        ({"waypoints": [[0, 0, 0], [5, 0, 0], [10, 0, 0]], "obstacles": [{"center": [5, 5, 0], "radius": -1}]},
         "radius"),
        ({"waypoints": [[0, 0, 0], [5, float("nan"), 0], [10, 0, 0]]}, "NaN"),
        ({"waypoints": [[0, 0, 0], [5, 0, 0], [10, 0, 0]], "obstacles": [{"centre": [5, 5, 0], "radius": 1}]},
         "'center'"),
    ],
)
def test_bad_scenario_files_are_rejected_with_a_message(tmp_path, capsys, content, message):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(content))
    rc = evaluate.main(["--suite", "custom", "--scenario-file", str(f), "--policy", "zero", "--episodes", "1"])
    assert rc == 2
    err = capsys.readouterr().err
    assert message in err and "bad.json" in err


def test_bad_arguments_exit_before_compiling(capsys):
    with pytest.raises(SystemExit):
        evaluate.main(["--suite", "custom"])
    assert "--scenario-file" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        evaluate.main(["--episodes", "0"])
    with pytest.raises(SystemExit):
        evaluate.main(["--suite", "custom", "--scenario-file", "/nonexistent.json"])
    with pytest.raises(SystemExit):
        evaluate.main(["--policy", "planner", "--action", "polar"])
    assert "--action polar: allowed offset, spherical" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # a learned policy flies the action it was trained with
        evaluate.main(["--policy", "runs/x", "--action", "spherical"])
    assert "only for --policy planner" in capsys.readouterr().err


def test_bad_policy_is_one_line_error(capsys):
    rc = evaluate.main(["--suite", "unseen", "--policy", "no-such-policy", "--episodes", "1"])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no-such-policy" in err and "planner" in err and "reactive" in err


@pytest.mark.parametrize("policy", ["reactive", "planner"])
def test_baseline_policies_run_on_a_custom_world(world_file, tmp_path, policy):
    """The LiDAR-reactive baseline and the privileged planner through the same CLI path as a trained policy
    (this world's sphere lies 9 m off the path: both leave it alone and succeed)."""
    out = tmp_path / "r.json"
    rc = evaluate.main(["--suite", "custom", "--scenario-file", str(world_file), "--policy", policy,
                        "--episodes", "2", "--json", str(out)])
    assert rc == 0
    (row,) = json.loads(out.read_text())["rows"]
    assert row["success_rate"] == 1.0, row


def test_controller_flag_picks_the_controller_kind(world_file, tmp_path, capsys):
    """``--controller dob`` flies the (zero-action) policy with the disturbance-observer controller; the JSON and
    the header name the kind; an unknown kind exits before compiling."""
    out = tmp_path / "r.json"
    rc = evaluate.main(["--suite", "custom", "--scenario-file", str(world_file), "--policy", "zero",
                        "--controller", "dob", "--episodes", "2", "--json", str(out)])
    assert rc == 0
    assert "controller: dob" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["controller"] == "dob"
    (row,) = data["rows"]
    assert row["success_rate"] == 1.0 and row["ape_m"] < 0.2, row
    with pytest.raises(SystemExit):
        evaluate.main(["--suite", "robustness", "--controller", "pid"])
    assert "--controller pid: allowed thesis, dob" in capsys.readouterr().err
