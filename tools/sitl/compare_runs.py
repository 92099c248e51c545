#!/usr/bin/env python3
"""The paper's equal-time and equal-distance comparison of two SITL run folders.

    tools/sitl/compare_runs.py RUN_A RUN_B [--json]
    tools/sitl/compare_runs.py --pairs RUN_A1 RUN_B1 RUN_A2 RUN_B2 ... [--json]

Each RUN is a gatsbi-sitl --out folder (coverage.csv: t_s,distance_m,inspected,inspectable, and
result.json for the planner's name), typically gatsbi and sip on the same scene. Equal time: both
runs at the time the shorter one ended (sim seconds). Equal distance: both runs when each had
flown the distance the shorter-flying one flew in all (the first coverage row at or past it).
Equal coverage: the distance and time each run took to inspect as many voxels as the one that
inspected fewer got in all (the first row at or past it), and the ratio of the two distances, the
first run's over the second's: against the oracle, the figure the distance target is set on.
With --pairs, each (A, B) pair is compared the same way (planner seeds against one oracle run, or
scene seeds each against its own), and the equal-coverage ratio's mean, minimum and maximum over
the pairs are given too: a single run's ratio moves by 10-20 % with a millimetre's difference early
in its flight, so a target is judged on the mean over seeds.
Exit 2 with a reason for a missing or malformed folder, or runs of different scenes.
"""
import csv
import json
import os
import sys


class RunError(Exception):
    pass


def load(folder):
    path = os.path.join(folder, "coverage.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise RunError(f"{path}: {e.strerror}")
    out = []
    for n, r in enumerate(rows, start=2):
        try:
            out.append((float(r["t_s"]), float(r["distance_m"]), int(r["inspected"]), int(r["inspectable"])))
        except (KeyError, TypeError, ValueError):
            raise RunError(f"{path}: line {n}: expected t_s,distance_m,inspected,inspectable")
    if not out:
        raise RunError(f"{path}: no rows")
    if any(b[0] < a[0] or b[1] < a[1] for a, b in zip(out, out[1:])):
        raise RunError(f"{path}: time or distance goes backwards")
    name, scene = os.path.basename(os.path.normpath(folder)), None
    try:
        with open(os.path.join(folder, "result.json")) as f:
            r = json.load(f)
        name, scene = r.get("planner", name), r.get("scene")
    except (OSError, ValueError):
        pass  # coverage alone is enough; the folder's name stands for the planner
    return {"folder": folder, "planner": name, "scene": scene, "rows": out}


def at_time(run, t_s):
    """Inspected at sim time t_s: the last row not after it."""
    best = run["rows"][0]
    for r in run["rows"]:
        if r[0] > t_s:
            break
        best = r
    return best


def at_distance(run, d_m):
    """Inspected when the run had flown d_m: the first row at or past it (the last row if never)."""
    for r in run["rows"]:
        if r[1] >= d_m:
            return r
    return run["rows"][-1]


def at_coverage(run, n):
    """The first row with at least n voxels inspected (None if never)."""
    for r in run["rows"]:
        if r[2] >= n:
            return r
    return None


def compare(a, b):
    if a["scene"] and b["scene"] and a["scene"] != b["scene"]:
        raise RunError(f"different scenes: {a['scene']} and {b['scene']}")
    t = min(a["rows"][-1][0], b["rows"][-1][0])
    d = min(a["rows"][-1][1], b["rows"][-1][1])
    n = min(a["rows"][-1][2], b["rows"][-1][2])
    res = {"scene": a["scene"] or b["scene"], "inspectable": a["rows"][-1][3], "equal_time_s": t, "equal_distance_m": d,
           "equal_coverage_voxels": n, "distance_ratio_at_equal_coverage": None, "runs": []}
    for run in (a, b):
        rt, rd, rc = at_time(run, t), at_distance(run, d), at_coverage(run, n)
        res["runs"].append({"planner": run["planner"], "folder": run["folder"],
                            "at_equal_time": {"inspected": rt[2], "distance_m": rt[1]},
                            "at_equal_distance": {"inspected": rd[2], "t_s": rd[0]},
                            "at_equal_coverage": {"distance_m": rc[1], "t_s": rc[0]},
                            "final": {"t_s": run["rows"][-1][0], "distance_m": run["rows"][-1][1], "inspected": run["rows"][-1][2]}})
    da, db = (r["at_equal_coverage"]["distance_m"] for r in res["runs"])
    if n > 0 and db > 0:
        res["distance_ratio_at_equal_coverage"] = da / db
    return res


def ratio_summary(ratios):
    """n, mean, min and max of a list of ratios (None for each but n when it is empty)."""
    return {"n": len(ratios), "mean": sum(ratios) / len(ratios) if ratios else None,
            "min": min(ratios) if ratios else None, "max": max(ratios) if ratios else None}


def compare_pairs(folders):
    pairs = [compare(load(a), load(b)) for a, b in zip(folders[0::2], folders[1::2])]
    ratios = [p["distance_ratio_at_equal_coverage"] for p in pairs if p["distance_ratio_at_equal_coverage"] is not None]
    return {"pairs": pairs, "distance_ratio_at_equal_coverage": ratio_summary(ratios)}


def main(argv):
    usage = "usage: compare_runs.py RUN_A RUN_B [--json] | --pairs RUN_A1 RUN_B1 [RUN_A2 RUN_B2 ...] [--json]"
    pairs_mode = "--pairs" in argv
    args = [x for x in argv if x not in ("--json", "--pairs")]
    if any(x.startswith("-") for x in args) or (len(args) != 2 if not pairs_mode else (len(args) < 2 or len(args) % 2 != 0)):
        print(usage, file=sys.stderr)
        return 2
    try:
        res = compare_pairs(args) if pairs_mode else compare(load(args[0]), load(args[1]))
    except RunError as e:
        print(f"compare_runs: {e}", file=sys.stderr)
        return 2
    if "--json" in argv:
        print(json.dumps(res))
        return 0
    if pairs_mode:
        for p in res["pairs"]:
            a, b = p["runs"]
            ratio = p["distance_ratio_at_equal_coverage"]
            print(f"{a['folder']} against {b['folder']}: {p['equal_coverage_voxels']} voxels, "
                  f"{a['at_equal_coverage']['distance_m']:.0f} m against {b['at_equal_coverage']['distance_m']:.0f} m"
                  + (f", {ratio:.2f} x" if ratio is not None else ""))
        s = res["distance_ratio_at_equal_coverage"]
        if s["n"]:
            print(f"distance ratio at equal coverage over {s['n']} pairs: mean {s['mean']:.2f}, min {s['min']:.2f}, max {s['max']:.2f}")
        return 0
    n = res["inspectable"]
    pct = lambda v: f"{v} ({100.0 * v / n:.1f} %)" if n else str(v)
    print(f"scene {res['scene']}, {n} inspectable voxels")
    print(f"equal time, {res['equal_time_s']:.0f} s:")
    for r in res["runs"]:
        print(f"  {r['planner']:<10} inspected {pct(r['at_equal_time']['inspected'])}, flown {r['at_equal_time']['distance_m']:.0f} m")
    print(f"equal distance, {res['equal_distance_m']:.0f} m:")
    for r in res["runs"]:
        print(f"  {r['planner']:<10} inspected {pct(r['at_equal_distance']['inspected'])}, at {r['at_equal_distance']['t_s']:.0f} s")
    print(f"equal coverage, {pct(res['equal_coverage_voxels'])}:")
    for r in res["runs"]:
        print(f"  {r['planner']:<10} flown {r['at_equal_coverage']['distance_m']:.0f} m, at {r['at_equal_coverage']['t_s']:.0f} s")
    ratio = res["distance_ratio_at_equal_coverage"]
    if ratio is not None:
        a, b = (r["planner"] for r in res["runs"])
        print(f"  {a} flew {ratio:.2f} x the distance {b} flew")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
