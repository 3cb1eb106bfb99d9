"""How the episodes of a recorded evaluation end (`piper eval --run RUN
--record FILE`, Push/Slide/PickAndPlace): where the object stops relative to
the goal, for the successes and for the failures, and how each failure
failed.

Usage: python3 bench/eval_failures.py FILE [--threshold 0.05]

Failure kinds (first that applies):
- untouched: the object never moved more than 5 mm;
- left the table: the object fell below the table top;
- near miss: it ended within 2x the success threshold of the goal;
- far: anything else.
A histogram of the final object-goal distance (1 cm bins) follows, with the
successes and failures counted separately: a policy that stops the object at
the edge of the success radius shows a pile-up just inside and just outside it.
Then success by where the goal is (on the table, or in the air: more than
1 cm above the object's start, as PickAndPlace samples half of its goals) and
by whether the object was lifted (more than 2 cm above its start): a policy
that pushes but never grasps solves the table goals alone.
"""
import argparse
import json
import math
from collections import Counter


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("--threshold", type=float, default=None,
                    help="success radius in m (default: the recording's)")
    args = ap.parse_args()
    rec = json.load(open(args.file))
    if not rec.get("has_object"):
        raise SystemExit(f"{args.file}: a task without an object ({rec.get('task')})")
    thr = args.threshold or rec["distance_threshold"]
    table_top = rec["table"]["center"][2] + rec["table"]["half_size"][2]
    kinds = Counter()
    final = []
    goals = Counter()
    for e in rec["episodes"]:
        st = e["steps"]
        o0 = st[0]["object"]
        air = st[0]["goal"][2] > o0[2] + 0.01
        lifted = max(s["object"][2] for s in st) > o0[2] + 0.02
        goals[("in the air" if air else "on the table", lifted, bool(e["success"]))] += 1
        d_end = math.dist(st[-1]["object"], st[-1]["goal"])
        final.append((d_end, bool(e["success"])))
        if e["success"]:
            continue
        moved = max(math.dist(s["object"][:2], o0[:2]) for s in st)
        if moved < 0.005:
            kinds["untouched"] += 1
        elif min(s["object"][2] for s in st) < table_top - 0.05:
            kinds["left the table"] += 1
        elif d_end < 2 * thr:
            kinds["near miss (< 2x threshold)"] += 1
        else:
            kinds["far"] += 1
    n = len(final)
    succ = sum(s for _, s in final)
    print(f"{args.file}: {rec['task']} {rec.get('algo')} at {rec.get('env_steps')} steps, "
          f"{n} episodes, success {succ}/{n}")
    print("failures:", ", ".join(f"{k} {v}" for k, v in kinds.most_common()) or "none")
    print("final object-goal distance (cm): successes | failures")
    bins_s = Counter(min(int(d * 100), 15) for d, s in final if s)
    bins_f = Counter(min(int(d * 100), 15) for d, s in final if not s)
    for b in range(16):
        label = f"{b:2d}-{b + 1:2d}" if b < 15 else "15+  "
        print(f"  {label} {bins_s[b]:3d} {'#' * bins_s[b]:<40} | {bins_f[b]:3d} {'#' * bins_f[b]}")
    print("success by goal (lifted = object > 2 cm above its start at some step):")
    for where in ("on the table", "in the air"):
        n_g = sum(v for (w, _, _), v in goals.items() if w == where)
        if n_g == 0:
            continue
        ok = sum(v for (w, _, s), v in goals.items() if w == where and s)
        up = sum(v for (w, l, _), v in goals.items() if w == where and l)
        up_ok = goals[(where, True, True)]
        print(f"  goal {where}: {n_g} episodes, success {ok}, lifted {up} (of them successes {up_ok})")


if __name__ == "__main__":
    main()
