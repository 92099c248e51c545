#!/usr/bin/env python3
"""Fly one setting over several planner seeds and compare each flight with the oracle's.

A single SITL flight is chaotic: another planner seed, or a change that does not touch the flight
at all, moves its distance by 10 % or more (tools/sitl/runner/README.md). Judge a setting over
seeds: this runs `gatsbi-sitl` once per scene with `--planner oracle` and once per planner seed
with the GATSBI loop, all with the same configuration and overrides, and prints for each flight
the voxels inspected, the distance and `compare_runs.py`'s ratio at equal coverage, then the mean,
the range and how many flights exceed --limit.

The arguments are in USAGE, below.

The configuration (default config/sitl.toml of the source tree) is copied per flight into
OUT/SCENE/seed_N.toml with `[planner] seed = N` and every --set applied; VALUE is TOML as written
in the file (strings quoted). Paths the configuration takes relative to its own folder
(exec.schedule_file, detector.model_file, mavlink.signing_key_file) are made absolute. The oracle
flies the configuration with the overrides and its own planner seed. A flight whose folder already
holds a result.json made from the same configuration text is not flown again (resume a sweep).
Exit 0 when every flight left a result.json, 1 when one did not, 2 on bad arguments.
"""
import concurrent.futures
import json
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_runs  # noqa: E402

USAGE = """usage: seed_sweep.py --sitl BIN --scene NAME|FILE [--scene ...] [--seeds 1-8|1,3,5] [--scene-seed N]
                     [--config FILE] [--set SECTION.KEY=VALUE ...] [--out DIR] [-j N]
                     [--max-sim-s S] [--limit R] [--json] [--dry-run]"""

SOURCE_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# Keys whose relative paths the loader takes from the configuration's folder, with the loader's
# defaults (core/config/params.cpp) for when the file leaves them out.
RELATIVE_PATH_KEYS = {("exec", "schedule_file"): "schedule.toml", ("detector", "model_file"): "../models/crackdet-v1.gcm",
                      ("mavlink", "signing_key_file"): ""}
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
SECTION_LINE = re.compile(r"^\s*\[([A-Za-z_][A-Za-z0-9_]*)\]\s*(#.*)?$")
KEY_LINE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*)$")


class SweepError(Exception):
    pass


def parse_seeds(text):
    seeds = []
    for part in text.split(","):
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", part.strip())
        if not m:
            raise SweepError(f"--seeds: '{part}' is not N or A-B")
        a, b = int(m.group(1)), int(m.group(2) or m.group(1))
        if b < a or b - a > 10000:
            raise SweepError(f"--seeds: bad range '{part}'")
        seeds.extend(range(a, b + 1))
    if not seeds or len(set(seeds)) != len(seeds):
        raise SweepError("--seeds: empty or repeated")
    return seeds


def parse_set(text):
    m = re.fullmatch(r"([^.=\s]+)\.([^.=\s]+)=(.+)", text)
    if not m or not NAME.match(m.group(1)) or not NAME.match(m.group(2)) or "\n" in text:
        raise SweepError(f"--set '{text}': expected SECTION.KEY=VALUE")
    return (m.group(1), m.group(2)), m.group(3).strip()


def toml_string(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def unquote(value):
    """The string a simple TOML value line holds ('"x"  # note' -> x), None when it is not one."""
    m = re.match(r'^"((?:[^"\\]|\\.)*)"\s*(#.*)?$', value.strip())
    return None if not m else re.sub(r"\\(.)", r"\1", m.group(1))


def derive_config(text, base_dir, overrides):
    """The configuration text with overrides {(section, key): toml_value} applied and the relative
    path keys made absolute against base_dir. Keys are replaced in place, or added to their section
    (a new section at the end when the file has none)."""
    lines = text.split("\n")
    section, found, section_end = None, {}, {}
    for i, line in enumerate(lines):
        m = SECTION_LINE.match(line)
        if m:
            section = m.group(1)
            section_end[section] = i + 1
            continue
        m = KEY_LINE.match(line)
        if m and section is not None:
            found[(section, m.group(1))] = i
            section_end[section] = i + 1
    values = dict(overrides)
    for key, default in RELATIVE_PATH_KEYS.items():
        if key in values:
            path = unquote(values[key])
        elif key in found:
            path = unquote(KEY_LINE.match(lines[found[key]]).group(2))
        else:
            path = default
        if path is None:
            raise SweepError(f"{key[0]}.{key[1]}: expected a quoted string")
        if path and not os.path.isabs(path):
            values[key] = toml_string(os.path.normpath(os.path.join(base_dir, path)))
    inserts = {}
    for (sec, key), value in values.items():
        if (sec, key) in found:
            lines[found[(sec, key)]] = f"{key} = {value}"
        elif sec in section_end:
            inserts.setdefault(section_end[sec], []).append(f"{key} = {value}")
        else:
            inserts.setdefault(len(lines), []).extend([f"[{sec}]", f"{key} = {value}"])
    out = []
    for i, line in enumerate(lines + [None]):
        out.extend(inserts.get(i, []))
        if line is not None:
            out.append(line)
    return "\n".join(out) + ("" if text.endswith("\n") else "\n")


def scene_label(scene):
    return os.path.splitext(os.path.basename(scene))[0] or "scene"


def flight(opts, scene, planner, seed, folder, config_text, dry_run):
    """Fly one run into folder (unless it holds a result of the same configuration); the command."""
    cfg = folder + ".toml"
    cmd = [opts["sitl"], "--scene", scene, "--planner", planner, "--config", cfg, "--out", folder, "--images", "none",
           "--no-oracle", "--json", "--max-sim-s", str(opts["max_sim_s"])]
    if opts["scene_seed"] is not None:
        cmd += ["--seed", str(opts["scene_seed"])]
    if dry_run:
        return {"command": cmd, "config": config_text, "flown": False}
    os.makedirs(os.path.dirname(folder), exist_ok=True)
    try:
        with open(cfg) as f:
            same = f.read() == config_text and os.path.exists(os.path.join(folder, "result.json"))
    except OSError:
        same = False
    if same:
        return {"command": cmd, "flown": False, "exit": 0}
    with open(cfg, "w") as f:
        f.write(config_text)
    result = os.path.join(folder, "result.json")
    if os.path.exists(result):
        os.remove(result)  # another configuration's: it must not pass for this one's
    with open(folder + ".log", "w") as log:
        rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
    return {"command": cmd, "flown": True, "exit": rc}


def summarise(rows, limit):
    ratios = [r["ratio"] for r in rows if r.get("ratio") is not None]
    s = compare_runs.ratio_summary(ratios)
    return {"flights": len(rows), "compared": s.pop("n"), **s, "over_limit": sum(1 for x in ratios if x > limit), "limit": limit}


def row_of(folder, oracle_folder, seed):
    row = {"seed": seed, "folder": folder}
    try:
        with open(os.path.join(folder, "result.json")) as f:
            res = json.load(f)
    except (OSError, ValueError) as e:
        row["error"] = f"no result.json ({e.__class__.__name__})"
        return row
    row.update({k: res.get(k) for k in ("inspected_voxels", "inspectable_with_margin_voxels", "flight_distance_m",
                                        "compute_s_max_iteration", "mission_ok", "finish_reason")})
    try:
        cmp = compare_runs.compare(compare_runs.load(folder), compare_runs.load(oracle_folder))
        row["ratio"] = cmp["distance_ratio_at_equal_coverage"]
        row["equal_coverage_voxels"] = cmp["equal_coverage_voxels"]
    except compare_runs.RunError as e:
        row["error"] = str(e)
    return row


def parse_args(argv):
    opts = {"scenes": [], "seeds": list(range(1, 9)), "scene_seed": None, "config": os.path.join(SOURCE_ROOT, "config", "sitl.toml"),
            "sets": {}, "out": "runs/sweep", "jobs": 2, "max_sim_s": 3600.0, "limit": 1.25, "json": False, "dry_run": False,
            "sitl": None}
    i = 0

    def value():
        nonlocal i
        i += 1
        if i >= len(argv):
            raise SweepError(f"{argv[i - 1]} needs a value")
        return argv[i]

    while i < len(argv):
        a = argv[i]
        try:
            if a == "--sitl":
                opts["sitl"] = value()
            elif a == "--scene":
                opts["scenes"].append(value())
            elif a == "--seeds":
                opts["seeds"] = parse_seeds(value())
            elif a == "--scene-seed":
                opts["scene_seed"] = int(value())
            elif a == "--config":
                opts["config"] = value()
            elif a == "--set":
                key, v = parse_set(value())
                if key == ("planner", "seed"):
                    raise SweepError("--set planner.seed: the sweep sets it (--seeds)")
                opts["sets"][key] = v
            elif a == "--out":
                opts["out"] = value()
            elif a == "-j":
                opts["jobs"] = int(value())
            elif a == "--max-sim-s":
                opts["max_sim_s"] = float(value())
            elif a == "--limit":
                opts["limit"] = float(value())
            elif a == "--json":
                opts["json"] = True
            elif a == "--dry-run":
                opts["dry_run"] = True
            else:
                raise SweepError(f"unknown argument '{a}'")
        except ValueError:
            raise SweepError(f"{a}: not a number: '{argv[i]}'")
        i += 1
    if not opts["sitl"] or not opts["scenes"]:
        raise SweepError("--sitl BIN and at least one --scene are required")
    if opts["jobs"] < 1 or not opts["max_sim_s"] > 0 or not opts["limit"] > 0 or (opts["scene_seed"] is not None and opts["scene_seed"] < 0):
        raise SweepError("-j, --max-sim-s and --limit must be positive, --scene-seed not negative")
    if len({scene_label(s) for s in opts["scenes"]}) != len(opts["scenes"]):
        raise SweepError("two --scene arguments share a name")
    return opts


def main(argv):
    try:
        opts = parse_args(argv)
        with open(opts["config"]) as f:
            base_text = f.read()
    except SweepError as e:
        print(f"seed_sweep: {e}\n{USAGE}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"seed_sweep: {opts['config']}: {e.strerror}", file=sys.stderr)
        return 2
    base_dir = os.path.dirname(os.path.abspath(opts["config"]))
    out = os.path.abspath(opts["out"])
    try:
        oracle_text = derive_config(base_text, base_dir, opts["sets"])
        texts = {seed: derive_config(base_text, base_dir, {**opts["sets"], ("planner", "seed"): str(seed)}) for seed in opts["seeds"]}
    except SweepError as e:
        print(f"seed_sweep: {e}", file=sys.stderr)
        return 2
    jobs = []
    for scene in opts["scenes"]:
        d = os.path.join(out, scene_label(scene))
        jobs.append((scene, "oracle", None, os.path.join(d, "oracle"), oracle_text))
        jobs += [(scene, "gatsbi", seed, os.path.join(d, f"seed_{seed}"), texts[seed]) for seed in opts["seeds"]]
    with concurrent.futures.ThreadPoolExecutor(opts["jobs"]) as pool:
        done = list(pool.map(lambda j: flight(opts, j[0], j[1], j[2], j[3], j[4], opts["dry_run"]), jobs))
    if opts["dry_run"]:
        print(json.dumps([{"scene": j[0], "planner": j[1], "seed": j[2], **r} for j, r in zip(jobs, done)]))
        return 0
    report, missing = {"config": os.path.abspath(opts["config"]), "sets": {f"{s}.{k}": v for (s, k), v in opts["sets"].items()},
                       "scene_seed": opts["scene_seed"], "scenes": []}, 0
    for scene in opts["scenes"]:
        d = os.path.join(out, scene_label(scene))
        oracle = os.path.join(d, "oracle")
        rows = [row_of(os.path.join(d, f"seed_{seed}"), oracle, seed) for seed in opts["seeds"]]
        missing += sum(1 for r in rows if "inspected_voxels" not in r) + (0 if os.path.exists(os.path.join(oracle, "result.json")) else 1)
        report["scenes"].append({"scene": scene_label(scene), "oracle": oracle, "flights": rows, "summary": summarise(rows, opts["limit"])})
    if opts["json"]:
        print(json.dumps(report))
    else:
        for s in report["scenes"]:
            print(f"{s['scene']} (oracle: {s['oracle']})")
            for r in s["flights"]:
                if "inspected_voxels" not in r or r.get("ratio") is None:
                    print(f"  seed {r['seed']:>4}: {r.get('error', 'no ratio')}")
                    continue
                print(f"  seed {r['seed']:>4}: {r['inspected_voxels']} voxels ({r['inspectable_with_margin_voxels']} with margins), "
                      f"{r['flight_distance_m']:.1f} m, ratio {r['ratio']:.3f}, largest iteration {r['compute_s_max_iteration']:.2f} s"
                      + ("" if r.get("mission_ok") else "  (mission not ok)"))
            m = s["summary"]
            if m["compared"]:
                print(f"  ratio over {m['compared']} flights: mean {m['mean']:.3f}, min {m['min']:.3f}, max {m['max']:.3f}, "
                      f"{m['over_limit']} over {m['limit']}")
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
