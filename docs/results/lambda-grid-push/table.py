"""The FetchPush λ grid of PIPER-CrossQ+HER from the run files committed here:
`lam-<λ>-42.metrics.csv` (each run's metrics.csv; `.partial` while a run is
unfinished). λ = 0 reads the baseline run `../energy/FetchPush-v4-crossq-goalerr-42.metrics.csv`
(the same preset without --physics: PIPER at λ = 0 adds exactly 0), and
λ = 0.005 (the default), when it has no file here, the first 160k steps of
Table 3's PIPER-CrossQ FetchPush run, `docs/reproduction/runs/FetchPush-v4-crossq-piper-42/`.

Runs: `sh docs/results/lambda-grid-push/run.sh PIPER RUNS_DIR` (seed 42,
160k env steps, `--algo crossq --preset reduced`, Gymnasium physics, no
demonstrations, 100 evaluation episodes every 20k steps).
Usage (repo root): python3 docs/results/lambda-grid-push/table.py
"""
import csv, os, statistics

HERE = os.path.dirname(os.path.abspath(__file__))
LAMBDAS = ["0", "0.001", "0.005", "0.01", "0.05", "0.1"]
BUDGET = 160000
BASELINE = os.path.join(HERE, "..", "energy", "FetchPush-v4-crossq-goalerr-42.metrics.csv")
TABLE3 = os.path.join(HERE, "..", "..", "reproduction", "runs", "FetchPush-v4-crossq-piper-42")


def load(lam):
    """The metrics file of λ's run, or None."""
    if lam == "0":
        return BASELINE
    for name in (f"lam-{lam}-42.metrics.csv", f"lam-{lam}-42.partial.metrics.csv"):
        path = os.path.join(HERE, name)
        if os.path.exists(path):
            return path
    table3 = os.path.join(TABLE3, "metrics.csv")
    if lam == "0.005" and os.path.exists(table3):
        return table3
    return None


def num(r, col):
    try:
        return float(r[col])
    except (KeyError, ValueError, TypeError):
        return None


def mean_of(rows, col):
    xs = [x for x in (num(r, col) for r in rows) if x is not None]
    return statistics.mean(xs) if xs else None


steps = list(range(20000, BUDGET + 1, 20000))
print("| λ | run | " + " | ".join(f"{s // 1000}k" for s in steps)
      + " | first ≥ 0.9 | final distance (mm) | λ·L_phys / abs(actor loss) | r_norm at the end | wall (s) |")
print("|---|---|" + "---|" * len(steps) + "---|---|---|---|---|")
for lam in LAMBDAS:
    path = load(lam)
    if path is None:
        print(f"| {lam} | not run |" + " |" * len(steps) + " | | | | |")
        continue
    rows = [r for r in csv.DictReader(open(path)) if int(r["env_steps"]) <= BUDGET]
    by = {int(r["env_steps"]): r for r in rows}
    cells = [f"{float(by[s]['success_rate']):.2f}" if s in by else "–" for s in steps]
    first = next((int(r["env_steps"]) for r in rows if float(r["success_rate"]) >= 0.9), None)
    last = rows[-1]
    fmt = lambda x, f: "–" if x is None else f.format(x)
    # A run is complete for the grid once it reached the grid's budget.
    done = int(last["env_steps"]) >= BUDGET
    kind = "baseline" if lam == "0" else ("finished" if done else "partial")
    print(f"| {lam} | {kind}, to {int(last['env_steps']) // 1000}k | " + " | ".join(cells)
          + f" | {fmt(first, '{}') if first is not None else '> ' + str(int(last['env_steps']))} "
          f"| {fmt(num(last, 'final_distance_mm'), '{:.1f}')} "
          f"| {fmt(mean_of(rows, 'phys_ratio'), '{:.2g}')} | {fmt(num(last, 'r_norm'), '{:.3f}')} "
          f"| {fmt(num(last, 'wall_s'), '{:.0f}')} |")
