"""The FetchReach SAC+HER λ grid from the committed run files in this directory:
`lam-<λ>.jsonl` (the `piper bench learn --json` lines, one per seed) and
`lam-<λ>-<seed>.metrics.csv` (each run's metrics.csv).

Runs (2026-12-17, seeds 42-44, 10k env steps, zoo preset, no demonstrations,
100 evaluation episodes every 1000 steps, in-process, the default PIPER
cadence of the cost model):
  piper bench learn --task FetchReach-v4 --algo sac --seeds 42,43,44 --steps 10000 \\
      --within 10000 --lambda-phys <λ> --json
Usage (repo root): python3 docs/results/lambda-grid/table.py
"""
import csv, json, os, statistics

HERE = os.path.dirname(os.path.abspath(__file__))
LAMBDAS = ["0", "0.001", "0.005", "0.01", "0.05", "0.1"]


def mean_of(rows, col):
    xs = []
    for r in rows:
        try:
            xs.append(float(r[col]))
        except (KeyError, ValueError, TypeError):
            pass
    return statistics.mean(xs) if xs else None


def at(rows, step, col):
    for r in rows:
        if int(r["env_steps"]) == step:
            return float(r[col])
    return None


print("| λ | seeds | steps to 95 % | success at 2000 steps | final distance, mean of last 5 evals (mm) | λ·L_phys / abs(actor loss) per step | reach term's share of the penalty | wall (s) |")
print("|---|---|---|---|---|---|---|---|")
for lam in LAMBDAS:
    path = os.path.join(HERE, f"lam-{lam}.jsonl")
    if not os.path.exists(path):
        print(f"| {lam} | not run | | | | | | |")
        continue
    runs = [json.loads(l) for l in open(path) if l.strip()]
    seeds = [r["seed"] for r in runs]
    s2k, dfin, ratio, share = [], [], [], []
    for s in seeds:
        rows = list(csv.DictReader(open(os.path.join(HERE, f"lam-{lam}-{s}.metrics.csv"))))
        s2k.append(at(rows, 2000, "success_rate"))
        dfin.append(statistics.mean(float(r["final_distance_mm"]) for r in rows[-5:]))
        ratio.append(mean_of(rows, "phys_ratio"))
        l, t = mean_of(rows, "l_phys"), mean_of(rows, "task_reach")
        share.append(t / (l + t) if l is not None and t is not None and l + t > 0 else None)
    fmt = lambda xs, f: ", ".join("–" if x is None else f.format(x) for x in xs)
    print(f"| {lam} | {fmt(seeds, '{}')} | {fmt([r['steps_to_95'] for r in runs], '{}')} "
          f"| {fmt(s2k, '{:.2f}')} | {fmt(dfin, '{:.1f}')} | {fmt(ratio, '{:.2g}')} "
          f"| {fmt(share, '{:.2f}')} | {fmt([r['wall_s'] for r in runs], '{:.0f}')} |")
