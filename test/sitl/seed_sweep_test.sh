#!/usr/bin/env bash
# tools/sitl/seed_sweep.py on the small block: two planner seeds and the oracle flown, each ratio
# the one compare_runs.py gives for the same folders, the summary from those ratios, the overrides
# and the absolute schedule path in each flight's configuration; a second sweep flies nothing
# again, another --set flies everything again; a configuration the runner refuses leaves no
# result and exit 1; bad arguments exit 2. Usage: seed_sweep_test.sh SITL SWEEP COMPARE WORKDIR CONFIG_DIR
set -u
sitl=$1; sweep=$2; compare=$3; work=$4; config=$5
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
python3 "$(dirname "$0")/block_stl.py" "$work/block.stl" || fail "block_stl"
# derive_config on the shipped configuration (read back with tomllib) and on mangled texts: it
# either gives a configuration holding the overrides or refuses with SweepError, never anything else.
python3 - "$sweep" "$config/sitl.toml" <<'PY' || fail "derive_config"
import importlib.util, os, random, sys, tomllib
spec = importlib.util.spec_from_file_location("seed_sweep", sys.argv[1]); sw = importlib.util.module_from_spec(spec); spec.loader.exec_module(sw)
text = open(sys.argv[2]).read(); base = os.path.dirname(sys.argv[2])
over = {("planner", "seed"): "7", ("planner", "stop_cost_s"): "1.5", ("brand", "new"): '"x"'}
t = tomllib.loads(sw.derive_config(text, base, over))
assert t["planner"]["seed"] == 7 and t["planner"]["stop_cost_s"] == 1.5 and t["brand"]["new"] == "x", t["planner"]
assert t["sitl"]["seed"] == tomllib.loads(text)["sitl"]["seed"] and t["exec"]["schedule_file"] == os.path.join(base, "schedule.toml")
assert t["detector"]["model_file"] == os.path.normpath(os.path.join(base, "../models/crackdet-v1.gcm"))
rng, lines, refused = random.Random(1), text.split("\n"), 0
for _ in range(3000):
    ls = [l for l in lines if rng.random() < 0.9]
    for _ in range(rng.randint(0, 8)):  # cut a character out of a line (quotes, brackets, '=')
        i = rng.randrange(len(ls)); j = rng.randrange(len(ls[i]) + 1); ls[i] = ls[i][:j] + ls[i][j + 1:]
    for _ in range(rng.randint(0, 4)):
        i = rng.randrange(len(ls) + 1); ls.insert(i, "".join(rng.choice('[]="#. \\ab=1\t') for _ in range(rng.randint(0, 12))))
    try:
        out = sw.derive_config("\n".join(ls), base, over)
    except sw.SweepError:
        refused += 1
        continue
    assert "stop_cost_s = 1.5" in out and "new = \"x\"" in out, out
print(f"PASS derive_config: shipped configuration read back, {refused} of 3000 mangled texts refused, the rest hold the overrides")
PY
run() { python3 "$sweep" --sitl "$sitl" --scene "$work/block.stl" --seeds 1-2 --config "$config/sitl.toml" --out "$work/out" --max-sim-s 600 --limit 1.0 --json "$@"; }
run --set planner.stop_cost_s=2.0 > "$work/a.json" 2> "$work/a.err" || fail "first sweep: exit $? $(tail -3 $work/a.err)"
python3 - "$work/a.json" "$compare" "$work/out/block" "$config" <<'PY' || exit 1
import json, subprocess, sys
rep, compare, d, config = json.load(open(sys.argv[1])), sys.argv[2], sys.argv[3], sys.argv[4]
s = rep["scenes"][0]
assert s["scene"] == "block" and [r["seed"] for r in s["flights"]] == [1, 2], s
ratios = []
for r in s["flights"]:
    want = json.loads(subprocess.run(["python3", compare, r["folder"], d + "/oracle", "--json"], capture_output=True, text=True, check=True).stdout)
    assert r["ratio"] is not None and abs(r["ratio"] - want["distance_ratio_at_equal_coverage"]) < 1e-12, (r, want)
    assert r["inspected_voxels"] > 0, r
    ratios.append(r["ratio"])
    cfg = open(r["folder"] + ".toml").read()
    assert f"seed = {r['seed']}" in cfg.split("[planner]")[1].split("\n[")[0], "planner seed not set"
    assert "stop_cost_s = 2.0" in cfg and f'schedule_file = "{config}/schedule.toml"' in cfg, cfg[:400]
m = s["summary"]
assert m["compared"] == 2 and abs(m["mean"] - sum(ratios) / 2) < 1e-12 and m["max"] == max(ratios) and m["min"] == min(ratios), m
assert m["over_limit"] == sum(1 for x in ratios if x > 1.0), m
print(f"PASS sweep: ratios {ratios[0]:.3f} / {ratios[1]:.3f}, mean {m['mean']:.3f}")
PY
stamp() { stat -c %Y.%N "$work/out/block/seed_1/result.json" "$work/out/block/seed_2/result.json" "$work/out/block/oracle/result.json" 2>/dev/null; }
before=$(stamp); sleep 1
run --set planner.stop_cost_s=2.0 > "$work/b.json" 2> "$work/b.err" || fail "second sweep: exit $?"
[ "$(stamp)" = "$before" ] || fail "the same sweep flew again"
cmp -s <(python3 -c "import json,sys; print([r['ratio'] for r in json.load(open(sys.argv[1]))['scenes'][0]['flights']])" "$work/a.json") \
       <(python3 -c "import json,sys; print([r['ratio'] for r in json.load(open(sys.argv[1]))['scenes'][0]['flights']])" "$work/b.json") || fail "resumed sweep reports other ratios"
echo "PASS resumed: nothing flown again"
run --seeds 1 --set planner.stop_cost_s=1.5 > "$work/c.json" 2> "$work/c.err" || fail "third sweep: exit $?"
for f in seed_1 oracle; do
  [ "$(stat -c %Y.%N $work/out/block/$f/result.json)" != "$(echo "$before" | grep "/$f/")" ] || fail "$f not flown again for another --set"
done
grep -q "stop_cost_s = 1.5" "$work/out/block/seed_1.toml" || fail "new --set not in the configuration"
echo "PASS another --set flies again"
run --seeds 1 --set nosuch.key=1 > "$work/d.json" 2> "$work/d.err"; rc=$?
[ $rc -eq 1 ] || fail "refused configuration: exit $rc, want 1"
python3 -c "import json,sys; r=json.load(open(sys.argv[1]))['scenes'][0]['flights'][0]; assert 'error' in r and 'ratio' not in r, r" "$work/d.json" || fail "refused flight reported with a ratio"
[ ! -e "$work/out/block/seed_1/result.json" ] || fail "an older result.json survived the refused configuration"
echo "PASS refused configuration: exit 1, no ratio"
for bad in "--seeds 3-1" "--seeds x" "--set planner.seed=4" "--set nodot=1" "-j 0" "--config $work/none.toml"; do
  python3 "$sweep" --sitl "$sitl" --scene "$work/block.stl" --out "$work/out" $bad > /dev/null 2> "$work/e.err"; rc=$?
  [ $rc -eq 2 ] || fail "'$bad': exit $rc, want 2"
  grep -q "seed_sweep: " "$work/e.err" || fail "'$bad': no reason given"
done
python3 "$sweep" --scene x > /dev/null 2>&1; [ $? -eq 2 ] || fail "no --sitl: want exit 2"
echo "PASS bad arguments refused with exit 2"
