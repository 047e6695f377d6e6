"""How the swarm's agents see each other: the LiDAR's detection range of another vehicle against the radius of the
sphere it appears as, and what that radius does to a swarm.

    python scripts/swarm_perception.py                          # both tables (docs/swarm.md), ~10 min on 2 vCPUs
    python scripts/swarm_perception.py --skip-flights           # the detection table only (seconds)

* **Detection** (`quadjax.swarm.perception.detection_table`): a sphere of radius r (the bubble ``agent_bubble_m``)
  at 2000 random bearings in the horizontal plane, and within +-30 deg of it, of a level quadcopter; the largest
  distance at which every bearing is seen, half of them, and the guaranteed ranges r / sin(12 deg) (horizontal)
  and r / sin(13.6 deg) (any bearing).
* **Flights**: a single-agent policy (``--policy``, default the shipped `spherical`) and the reactive baseline
  on ``--row`` (default swap-16) for each bubble radius,
  ``--episodes`` episodes from the suite's seed of that row.
"""

from __future__ import annotations

import argparse
import json

from quadjax.agents.reactive import reactive_policy
from quadjax.evaluation import swarm as es
from quadjax.policies import load_policy_fn
from quadjax.swarm.perception import detection_table


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--row", default="swap-16", choices=list(es.ROWS))
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--bubbles", default="0.5,1,2,3", help="bubble radii [m], comma-separated")
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--skip-flights", action="store_true")
    p.add_argument("--policy", default="spherical",
                   help="the single-agent policy every agent flies (as evaluate.py --policy)")
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    out: dict = {"detection": {}}
    print("| bubble radius | elevations | seen at every bearing up to | at half of them up to | guaranteed "
          "(horizontal / any bearing) |\n|---|---|---|---|---|")
    for elevation in (0.0, 30.0):
        rows = detection_table(max_elevation_deg=elevation)
        out["detection"][str(elevation)] = rows
        for r in rows:
            print(f"| {r['radius_m']:g} m | +-{elevation:g} deg | {r['seen_all_m']:g} m | {r['seen_half_m']:g} m "
                  f"| {r['guaranteed_horizontal_m']:g} / {r['guaranteed_any_bearing_m']:g} m |")
    if not args.skip_flights:
        _, shipped = load_policy_fn(args.policy)
        policies = [(args.policy, shipped, dict(shipped.env_options)), ("reactive", reactive_policy, {})]
        seed = args.seed + list(es.ROWS).index(args.row)
        print(f"\n{args.row}, {args.episodes} episodes\n\n| bubble | policy | success | agent collision | deadlock "
              "| min distance (mean) |\n|---|---|---|---|---|---|")
        out["flights"] = []
        for bubble in (float(b) for b in args.bubbles.split(",")):
            for name, policy, options in policies:
                row = es.evaluate_row(args.row, policy, args.episodes, seed, {**options, "agent_bubble_m": bubble})
                row.update(policy=name, agent_bubble_m=bubble)
                out["flights"].append(row)
                print(f"| {bubble:g} m | {name} | {100 * row['success_rate']:.1f} % "
                      f"| {100 * row['agent_collision_rate']:.1f} % | {100 * row['deadlock_rate']:.1f} % "
                      f"| {row['min_distance_mean_m']:.2f} m |", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
