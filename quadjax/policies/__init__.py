"""Policies for evaluation: the controller alone, trained checkpoints, and the policy shipped in the package.

Also holds the thesis's reported numbers (Tables 4.1-4.3) to print beside ours.
"""

from __future__ import annotations

from pathlib import Path

from quadjax.agents.policy import Policy, PolicyFn
from quadjax.env.construct import observation_options
from quadjax.evaluation.episodes import zero_policy

PACKAGE_POLICY_DIR = Path(__file__).resolve().parent
#: The shipped default (``--policy default`` or none): the spherical waypoint action flown by the disturbance-observer
#: controller; `spherical_wind` fine-tuned toward the path with a strong needless-offset term, five times the
#: collision penalty and LiDAR dropout, in wind and under model error (`configs/default.yaml`, seed 2).
DEFAULT_POLICY = PACKAGE_POLICY_DIR / "default"
#: Other policies shipped in the package, by ``--policy`` name: "spherical_wind", the earlier default (the same action
#: and controller, trained from scratch in wind and under model error with a weaker needless-offset term,
#: `configs/spherical_wind.yaml`, seed 2; the start of the default's fine-tune); "spherical", the default before it
#: (the same action flown by the thesis's controller, trained in still air, `configs/spherical_dagger.yaml`, seed 1);
#: "offset", in the thesis's waypoint-offset action (`configs/offset_dagger.yaml`, seed 2); "swarm",
#: `spherical_wind` fine-tuned on every agent of swarms of 8 (`configs/swarm.yaml`, seed 0; what
#: `evaluate.py --suite swarm` flies by default). Their results: RESULTS.md.
PACKAGED_POLICIES = {"spherical_wind": PACKAGE_POLICY_DIR / "spherical_wind",
                     "spherical": PACKAGE_POLICY_DIR / "spherical", "offset": PACKAGE_POLICY_DIR / "offset",
                     "swarm": PACKAGE_POLICY_DIR / "swarm"}

# Thesis Table 4.1 (controller), 4.2 (standard) and 4.3 (unseen); rates as fractions, None = not reported.
THESIS_RESULTS: dict[str, dict[str, float | None]] = {
    "beginner-on-path": {"success": 1.00, "progression": 1.00, "ape_m": 0.05},
    "beginner-off-path": {"success": 1.00, "progression": 1.00, "ape_m": 0.18},
    "beginner": {"success": 0.91, "collision": None, "progression": 0.94, "ape_m": 3.05},
    "intermediate": {"success": 0.72, "collision": 0.18, "progression": 0.83, "ape_m": 3.57},
    "proficient": {"success": 0.44, "collision": 0.44, "progression": 0.66, "ape_m": 3.03},
    "expert": {"success": 0.31, "collision": 0.57, "progression": 0.59, "ape_m": 3.70},
    "helix": {"success": 1.00, "collision": 0.00, "progression": 1.00, "ape_m": 6.81},
    "dead_end": {"success": 0.20, "collision": 0.80, "progression": 0.55, "ape_m": 4.30},
    "vertical": {"success": 0.88, "collision": 0.00, "progression": 0.88, "ape_m": 4.82},
    "horizontal": {"success": 1.00, "collision": 0.00, "progression": 1.00, "ape_m": 4.40},
}


#: ``--policy`` names that are not files: the baselines and the privileged upper bound ("planner").
NAMED_POLICIES = ("zero", "controller", "reactive", "planner", "default", *PACKAGED_POLICIES)


def shipped_policy_path(name: str) -> Path | None:
    """The directory of the policy shipped under ``name`` (``"default"`` or a name of `PACKAGED_POLICIES`), or None
    when ``name`` names none of them or a local file or directory of that name exists (a local path wins)."""
    if Path(name).exists():
        return None
    return DEFAULT_POLICY if name == "default" else PACKAGED_POLICIES.get(name)


def load_policy_fn(spec: str | None) -> tuple[str, PolicyFn]:
    """Resolve ``--policy``: None (shipped default), 'zero'/'controller', 'reactive' (LiDAR heuristic,
    `quadjax.agents.reactive`), 'planner' (privileged, `quadjax.agents.planner`), a name of
    `PACKAGED_POLICIES` (another policy shipped in the package), a run directory or a checkpoint; 'default' names
    the shipped default (as for
    ``python -m quadjax.export default``)."""
    shipped = None if spec is None else shipped_policy_path(spec)
    if spec == "default" and shipped is not None:
        spec = None
    if spec in ("zero", "controller"):
        return "controller (zero action)", zero_policy
    if spec == "reactive":
        from quadjax.agents.reactive import reactive_policy

        return "reactive (LiDAR potential field)", reactive_policy
    if spec == "planner":
        from quadjax.agents.planner import make_planner_policy

        return "planner (privileged, knows the spheres)", make_planner_policy()
    packaged = spec is not None and shipped is not None
    path = DEFAULT_POLICY if spec is None else (shipped or Path(spec))
    if not path.exists():
        if spec is None:
            raise FileNotFoundError(
                f"no policy is shipped at {path}; pass --policy RUN_DIR|CHECKPOINT|zero"
            )
        raise FileNotFoundError(
            f"--policy {spec}: no such run directory or checkpoint (or one of {', '.join(NAMED_POLICIES)})"
        )
    from quadjax.training.checkpoint import load_policy

    loaded = load_policy(path)
    name = "shipped default" if spec is None else (f"shipped {spec}" if packaged else str(spec))
    # what the policy observes beyond the thesis's scan (its LiDAR history) and what its actions mean
    options = observation_options(loaded.config.env_overrides)
    return name, Policy(loaded.deterministic_policy_fn(), env_options=options)
