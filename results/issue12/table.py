# The spherical students over training seeds 1-3 and evaluation seeds 12345 / 31337: python results/issue12/table.py
import json, numpy as np, os
rows = ["beginner","intermediate","proficient","expert","dead_end","wall_gap","forest","slalom","helix","vertical","horizontal"]
def load(files):
    out = {}
    for f in files:
        if not os.path.exists(f): continue
        for r in json.load(open(f))["rows"]:
            out.setdefault(r["scenario"], []).append((r["success_rate"] * 100, r["ape_m"]))
    return out
seeds = {1: ["results/issue12/sph1_sub_s12345.json", "results/issue12/sph1_sub_s31337.json", "results/issue12/sph1_unseen_s12345.json", "results/issue12/sph1_unseen_s31337.json"],
         2: ["results/issue12/sph2_all_s12345.json", "results/issue12/sph2_all_s31337.json"],
         3: ["results/issue12/sph3_all_s12345.json", "results/issue12/sph3_all_s31337.json"]}
per = {s: load(f) for s, f in seeds.items()}
print("| row (S = 12345 / 31337) | seed 1 | seed 2 | seed 3 | mean ± sd over seeds |")
print("|---|---|---|---|---|")
for row in rows:
    cells, means = [], []
    for s in (1, 2, 3):
        v = per[s].get(row, [])
        cells.append(" / ".join(f"{x[0]:.0f}" for x in v) or "–")
        if len(v) == 2: means.append(np.mean([x[0] for x in v]))
    m = f"{np.mean(means):.1f} ± {np.std(means, ddof=1):.1f}" if len(means) > 1 else "–"
    print(f"| {row} | {' | '.join(cells)} | {m} |")
ape = [np.mean([x[1] for x in per[s].get('beginner', [])]) for s in (1,2,3) if per[s].get('beginner')]
print("beginner APE per seed", np.round(ape, 3))
rnd = [np.mean([np.mean([x[0] for x in per[s][r]]) for r in ("intermediate","proficient","expert")]) for s in (1,2,3) if all(len(per[s].get(r,[]))==2 for r in ("intermediate","proficient","expert"))]
nov = [np.mean([np.mean([x[0] for x in per[s][r]]) for r in ("wall_gap","forest","slalom")]) for s in (1,2,3) if all(len(per[s].get(r,[]))==2 for r in ("wall_gap","forest","slalom"))]
print("random", np.round(rnd,1), "novel", np.round(nov,1))
if len(rnd) > 1: print(f"random {np.mean(rnd):.1f} ± {np.std(rnd, ddof=1):.1f}, novel {np.mean(nov):.1f} ± {np.std(nov, ddof=1):.1f}")
