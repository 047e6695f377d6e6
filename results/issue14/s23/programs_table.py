"""Issue 14, session 23: read the inventory `programs.py` wrote: compile seconds by program name (compilations
that were not persistent-cache hits), how many compilations and tests each name has, and the largest single
compilations with their tests.

    python results/issue14/s23/programs_table.py results/issue14/s23/programs.json [TOP=40]
"""
import collections
import json
import sys

data = json.load(open(sys.argv[1]))
top = int(sys.argv[2]) if len(sys.argv) > 2 else 40
events = data["events"]
hits = collections.Counter((e["test"], e["name"]) for e in events if e["kind"] == "hit")
compiles = [e for e in events if e["kind"] == "compile"]
total = sum(e["s"] for e in compiles)
print(f"{len(compiles)} compilations, {total:.0f} s; persistent-cache hits {sum(hits.values())}; "
      f"tests' wall {sum(data['walls'].values()):.0f} s")
by_name = collections.defaultdict(lambda: [0.0, 0, set()])
for e in compiles:
    row = by_name[e["name"]]
    row[0] += e["s"]
    row[1] += 1
    row[2].add(e["test"].split("::")[0] if e["test"] else "(collection)")
print(f"\n{'seconds':>8} {'count':>5}  name  (test files)")
for name, (s, n, files) in sorted(by_name.items(), key=lambda kv: -kv[1][0])[:top]:
    print(f"{s:8.1f} {n:5d}  {name[:60]}  ({', '.join(sorted(f.replace('tests/', '') for f in files))[:120]})")
print("\nlargest single compilations (>= 5 s):")
for e in sorted(compiles, key=lambda e: -e["s"]):
    if e["s"] < 5:
        break
    print(f"{e['s']:6.1f} {e['name'][:40]:40s} {str(e['test'])[:110]}")
