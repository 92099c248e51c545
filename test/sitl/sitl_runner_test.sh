#!/usr/bin/env bash
# gatsbi-sitl end to end: a lap on a scene, determinism, refused inputs. Usage: sitl_runner_test.sh SITL CASE WORKDIR
set -u
sitl=$1; case_=$2; work=$3
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
json_field() { python3 -c "import json,sys; d=json.loads(open(sys.argv[1]).read().strip().splitlines()[-1]); print(d[sys.argv[2]])" "$1" "$2"; }
case "$case_" in
  lap)
    "$sitl" --scene arch_bridge --out "$work/run" --json > "$work/out.txt" 2> "$work/err.txt" || fail "exit $? $(tail -3 $work/err.txt)"
    for f in result.json path.csv captures.csv coverage.csv faces.csv scene_infrastructure.stl flight.log map.bt; do
      [ -s "$work/run/$f" ] || fail "missing $f"
    done
    python3 - "$work" <<'PY' || exit 1
import json, sys, csv
w = sys.argv[1]
last = open(w + "/out.txt").read().strip().splitlines()[-1]
d = json.loads(last)
for k in ["scene","object_voxels","inspectable_voxels","inspected_voxels","flight_time_s","flight_distance_m",
          "compute_s_max_iteration","compute_s_total","replans","oracle_distance_m","log_sha256"]:
    assert k in d, k
assert d == json.load(open(w + "/run/result.json")), "stdout json != result.json"
assert d["mission_phase"] == "done" and d["waypoints_reached"] == d["waypoints"], d
assert d["flight_distance_m"] > 100 and d["inspected_voxels"] == 0 and d["inspectable_voxels"] > 0
assert d["map_infrastructure_voxels"] > 0.5 * d["object_voxels"], "labels did not reach the map"
rows = list(csv.reader(open(w + "/run/path.csv")))[1:]
ts = [float(r[0]) for r in rows]
assert max(b - a for a, b in zip(ts, ts[1:])) <= 0.1001, "path.csv below 10 Hz"
faces = list(csv.reader(open(w + "/run/faces.csv")))
assert len(faces) - 1 == d["exposed_faces"]
print("PASS lap", d["sim_time_s"], "s simulated in", d["wall_time_s"], "s")
PY
    ;;
  determinism)
    for k in a b; do
      "$sitl" --scene arch_bridge --seed 3 --out "$work/$k" --json --max-sim-s 30 > "$work/$k.txt" 2>/dev/null
      rc=$?; [ $rc -le 1 ] || fail "run $k exit $rc"
    done
    a=$(json_field "$work/a.txt" log_sha256); b=$(json_field "$work/b.txt" log_sha256)
    [ -n "$a" ] && [ "$a" = "$b" ] || fail "log_sha256 differs: $a vs $b"
    cmp -s "$work/a/flight.log" "$work/b/flight.log" || fail "flight.log differs"
    [ "$a" = "$(sha256sum "$work/a/flight.log" | cut -d' ' -f1)" ] || fail "log_sha256 is not sha256(flight.log)"
    echo "PASS determinism $a"
    ;;
  refused)
    expect2() {  # name, file-or-args...
      local name=$1; shift
      "$sitl" "$@" --out "$work/o" > "$work/$name.out" 2> "$work/$name.err"; local rc=$?
      [ $rc -eq 2 ] || fail "$name: exit $rc, want 2"
      [ -s "$work/$name.err" ] || fail "$name: no reason given"
      echo "  $name: $(head -1 "$work/$name.err")"
    }
    head -c 100 /dev/urandom > "$work/bad.stl"
    python3 - "$work" <<'PY'
import struct, sys
w = sys.argv[1]
open(w + "/empty.stl", "wb").write(b"\0" * 80 + struct.pack("<I", 0))
tri = lambda v: struct.pack("<12fH", 0, 0, 1, *v, 0)
open(w + "/huge.stl", "wb").write(b"\0" * 80 + struct.pack("<I", 1) + tri([0, 0, 0, 1e9, 0, 0, 0, 1e9, 0]))
open(w + "/trunc.stl", "wb").write(b"\0" * 80 + struct.pack("<I", 10) + tri([0, 0, 0, 1, 0, 0, 0, 1, 0]))
open(w + "/ascii.stl", "w").write("solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 zz\n")
PY
    expect2 bad --scene "$work/bad.stl"
    expect2 empty --scene "$work/empty.stl"
    expect2 huge --scene "$work/huge.stl"
    expect2 truncated --scene "$work/trunc.stl"
    expect2 ascii --scene "$work/ascii.stl"
    expect2 missing --scene "$work/nope.stl"
    expect2 unknown_scene --scene no_such_scene
    for p in gatsbi oracle sip frontier; do
      expect2 planner_$p --scene arch_bridge --planner $p
      grep -q "planner $p is not built yet" "$work/planner_$p.err" || fail "planner $p message"
    done
    echo "PASS refused"
    ;;
  *) fail "unknown case $case_" ;;
esac
