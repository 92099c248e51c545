#!/usr/bin/env bash
# tools/sitl/compare_runs.py on two hand-made run folders: the equal-time, equal-distance and
# equal-coverage figures it must find, the mean over pairs (--pairs), and the refusals (missing
# folder, malformed row, different scenes, an odd number of folders with --pairs).
set -u
script=$1
work=$2
rm -rf "$work" && mkdir -p "$work/a" "$work/b" "$work/c" "$work/bad"
fail() { echo "FAIL: $*"; exit 1; }
# a: slow and thorough, flies 100 m in 100 s. b: fast, 300 m in 60 s, then done.
printf 't_s,distance_m,inspected,inspectable\n0,0,0,50\n30,30,10,50\n60,60,20,50\n100,100,40,50\n' > "$work/a/coverage.csv"
printf 't_s,distance_m,inspected,inspectable\n0,0,0,50\n30,150,15,50\n60,300,25,50\n' > "$work/b/coverage.csv"
echo '{"planner": "gatsbi", "scene": "block"}' > "$work/a/result.json"
echo '{"planner": "sip", "scene": "block"}' > "$work/b/result.json"
out=$(python3 "$script" "$work/a" "$work/b" --json) || fail "exit $?"
python3 - "$out" <<'PY' || exit 1
import json, sys
r = json.loads(sys.argv[1])
def check(cond, what):
    if not cond:
        print("FAIL:", what, r); sys.exit(1)
check(r["equal_time_s"] == 60 and r["equal_distance_m"] == 100, "equal time 60 s, equal distance 100 m")
a, b = r["runs"]
check(a["planner"] == "gatsbi" and b["planner"] == "sip", "names from result.json")
check(a["at_equal_time"]["inspected"] == 20 and b["at_equal_time"]["inspected"] == 25, "inspected at 60 s")
check(a["at_equal_distance"]["inspected"] == 40 and b["at_equal_distance"]["inspected"] == 15, "inspected at 100 m")
check(b["at_equal_distance"]["t_s"] == 30, "b passed 100 m at its 30 s row")
check(r["equal_coverage_voxels"] == 25, "equal coverage: the fewer inspected in all")
check(a["at_equal_coverage"] == {"distance_m": 100, "t_s": 100}, "a first had 25 at its 100 m row")
check(b["at_equal_coverage"] == {"distance_m": 300, "t_s": 60}, "b first had 25 at its 300 m row")
check(abs(r["distance_ratio_at_equal_coverage"] - 1 / 3) < 1e-12, "a flew a third of b's distance to get there")
PY
text=$(python3 "$script" "$work/a" "$work/b") || fail "text exit $?"
grep -q "equal distance, 100 m" <<<"$text" || fail "text table"
grep -q "gatsbi flew 0.33 x the distance sip flew" <<<"$text" || fail "text ratio"
# Pairs: (a, b) and (b, a) give 1/3 and 3; the mean, minimum and maximum over them.
out=$(python3 "$script" --pairs "$work/a" "$work/b" "$work/b" "$work/a" --json) || fail "pairs exit $?"
python3 - "$out" <<'PY' || exit 1
import json, sys
r = json.loads(sys.argv[1])
s = r["distance_ratio_at_equal_coverage"]
if not (len(r["pairs"]) == 2 and s["n"] == 2 and abs(s["mean"] - (1 / 3 + 3) / 2) < 1e-12 and abs(s["min"] - 1 / 3) < 1e-12 and abs(s["max"] - 3) < 1e-12):
    print("FAIL: pairs", r); sys.exit(1)
PY
text=$(python3 "$script" --pairs "$work/a" "$work/b" "$work/b" "$work/a") || fail "pairs text exit $?"
grep -q "over 2 pairs: mean 1.67, min 0.33, max 3.00" <<<"$text" || fail "pairs text: $text"
python3 "$script" --pairs "$work/a" "$work/b" "$work/a" 2>"$work/err"; [ $? -eq 2 ] && grep -q "usage" "$work/err" || fail "odd pairs"
# Refusals: exit 2 with a reason.
python3 "$script" "$work/a" "$work/missing" 2>"$work/err"; [ $? -eq 2 ] && grep -q "coverage.csv" "$work/err" || fail "missing folder"
printf 't_s,distance_m,inspected,inspectable\n0,0,x,50\n' > "$work/bad/coverage.csv"
python3 "$script" "$work/a" "$work/bad" 2>"$work/err"; [ $? -eq 2 ] && grep -q "line 2" "$work/err" || fail "malformed row"
cp "$work/b/coverage.csv" "$work/c/coverage.csv"
echo '{"planner": "sip", "scene": "silo"}' > "$work/c/result.json"
python3 "$script" "$work/a" "$work/c" 2>"$work/err"; [ $? -eq 2 ] && grep -q "different scenes" "$work/err" || fail "different scenes"
echo PASS
