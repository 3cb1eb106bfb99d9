"""Eval success (and final distance) of committed runs side by side, as a
Markdown table: one row per run, one column per evaluation step.

Usage (repo root):
  python3 docs/results/energy/curves.py [--every 20000] [--distance] LABEL=FILE.metrics.csv ...
A run that has no evaluation at a step (stopped before it) shows "—".
"""
import argparse
import csv


def load(path):
    with open(path) as f:
        return {int(r["env_steps"]): r for r in csv.DictReader(f)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--every", type=int, default=20000)
    ap.add_argument("--until", type=int, default=None)
    ap.add_argument("--distance", action="store_true", help="also a final-distance row per run (mm)")
    ap.add_argument("runs", nargs="+", help="LABEL=FILE")
    a = ap.parse_args()
    runs = []
    for spec in a.runs:
        label, path = spec.split("=", 1)
        runs.append((label, load(path)))
    last = a.until or max(max(r) for _, r in runs)
    steps = list(range(a.every, last + 1, a.every))
    head = ["run"] + [f"{s // 1000}k" for s in steps]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for label, rows in runs:
        cells = [f"{float(rows[s]['success_rate']):.2f}" if s in rows else "—" for s in steps]
        print(f"| {label}: success | " + " | ".join(cells) + " |")
        if a.distance:
            cells = [f"{float(rows[s]['final_distance_mm']):.0f}" if s in rows else "—" for s in steps]
            print(f"| {label}: distance (mm) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
