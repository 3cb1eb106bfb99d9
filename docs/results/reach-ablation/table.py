"""The FetchReach SAC+HER ablation table (baseline, PIPER default, PIPER residual-only) from the
committed run files in this directory: `<variant>.jsonl` (the `piper bench learn --json` lines,
one per seed) and `<variant>-<seed>.metrics.csv` (each run's metrics.csv).

Usage (repo root): python3 docs/results/reach-ablation/table.py
"""
import csv, json, os, statistics

HERE = os.path.dirname(os.path.abspath(__file__))
VARIANTS = [("base", "SAC+HER"), ("piper", "PIPER-SAC (residual + reach term)"),
            ("residual", "PIPER-SAC, residual only (reach term off)")]


def share(rows):
    """Mean over evaluations of the reach term's share of the penalty (before λ)."""
    out = []
    for r in rows:
        try:
            l, t = float(r["l_phys"]), float(r["task_reach"] or 0.0)
        except (KeyError, ValueError):
            continue
        if l + t > 0:
            out.append(t / (l + t))
    return statistics.mean(out) if out else None


print("| variant | seeds | steps to 95 % | final success | final distance (mm) | wall (s) | reach term's share of the penalty | r_norm at the end |")
print("|---|---|---|---|---|---|---|---|")
for key, name in VARIANTS:
    runs = [json.loads(l) for l in open(os.path.join(HERE, f"{key}.jsonl"))]
    seeds = [r["seed"] for r in runs]
    shares, rnorm = [], []
    for s in seeds:
        path = os.path.join(HERE, f"{key}-{s}.metrics.csv")
        rows = list(csv.DictReader(open(path)))
        sh = share(rows)
        if sh is not None:
            shares.append(sh)
        if rows and rows[-1].get("r_norm"):
            rnorm.append(float(rows[-1]["r_norm"]))
    fmt = lambda xs, f: ", ".join(f.format(x) for x in xs)
    print(f"| {name} | {fmt(seeds, '{}')} | {fmt([r['steps_to_95'] for r in runs], '{}')} "
          f"| {fmt([r['final_success'] for r in runs], '{:.2f}')} "
          f"| {fmt([r['final_distance_mm'] for r in runs], '{:.1f}')} "
          f"| {fmt([r['wall_s'] for r in runs], '{:.0f}')} "
          f"| {fmt(shares, '{:.2f}') if shares else '–'} | {fmt(rnorm, '{:.2f}') if rnorm else '–'} |")
