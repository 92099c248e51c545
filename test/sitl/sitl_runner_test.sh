#!/usr/bin/env bash
# gatsbi-sitl end to end: a lap on a scene, an inspection of a small structure by the GATSBI loop and
# by the oracle (checked from the run folder as an outside checker would), determinism, refused
# inputs, the LiDAR revolution stride. Usage: sitl_runner_test.sh SITL CASE WORKDIR [CONFIG_DIR]
set -u
sitl=$1; case_=$2; work=$3
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
# A small structure: a 6 m x 3 m x 4 m block (binary STL), off the voxel grid; raised by $2 m.
block_stl() { python3 "$(dirname "$0")/block_stl.py" "$1" "${2:-0}" || fail "block_stl"; }
# The run folder seen by an outside checker: captures.csv rows, faces.csv's inspected faces and
# their voxels against result.json.
check_folder() {
  python3 - "$1" "$2" <<'PY' || exit 1
import json, sys, csv
run, min_pct = sys.argv[1], float(sys.argv[2])
d = json.load(open(run + "/result.json"))
for k in ["scene","object_voxels","inspectable_voxels","inspected_voxels","flight_time_s","flight_distance_m",
          "compute_s_max_iteration","compute_s_total","replans","oracle_distance_m","log_sha256"]:
    assert k in d, k
caps = list(csv.reader(open(run + "/captures.csv")))
assert caps[0] == ["t_s","x_m","y_m","z_m","axis_x","axis_y","axis_z","image"], caps[0]
assert len(caps) - 1 == d["captures"], (len(caps) - 1, d["captures"])
for r in caps[1:]:
    ax = [float(x) for x in r[4:7]]
    assert abs(sum(a * a for a in ax) - 1) < 1e-3, r
faces = list(csv.DictReader(open(run + "/faces.csv")))
assert len(faces) == d["exposed_faces"]
seen = set()
for f in faces:
    if f["inspected"] == "1":
        assert 0 <= int(f["capture_index"]) < d["captures"], f
        assert 2.0 - 1e-6 <= float(f["distance_m"]) <= 5.0 + 1e-6 and float(f["angle_deg"]) <= 20.0 + 1e-6, f
        seen.add((f["i"], f["j"], f["k"]))
    else:
        assert f["capture_index"] == "-1", f
assert len(seen) == d["inspected_voxels"], (len(seen), d["inspected_voxels"])
assert d["mission_phase"] == "done" and d["mission_ok"], d["mission_phase"]
# Every inspectable voxel left BN has one reason; the margin set is a subset; the flight side
# placed the LiDAR within a quarter of a degree of the truth 99 % of the time (the emulated
# airframe's attitude lag, ATTITUDE at 100 Hz and the packet-based sensor clock; 3.5 degrees
# without them), and within 2.5 degrees always: a single 10 Hz sample can catch the airframe
# stopping hard at the end of a leg (1.93 degrees once, the block at 102.5 s, while the p99 was
# 0.11).
assert sum(d["uninspected_bn_why"].values()) == d["uninspected_by_map_label"]["bn"], (d["uninspected_bn_why"], d["uninspected_by_map_label"])
assert 0 < d["inspectable_with_margin_voxels"] <= d["inspectable_voxels"], d["inspectable_with_margin_voxels"]
assert 0 < d["sensor_attitude_error_p99_deg"] < 0.25 and d["sensor_attitude_error_max_deg"] < 2.5 and d["sensor_position_error_max_m"] < 0.1, (
    d["sensor_attitude_error_p99_deg"], d["sensor_attitude_error_max_deg"], d["sensor_position_error_max_m"])
pct = 100.0 * d["inspected_voxels"] / d["inspectable_voxels"]
assert pct >= min_pct, f"inspected {d['inspected_voxels']} of {d['inspectable_voxels']} ({pct:.1f} %) < {min_pct} %"
print(f"PASS {d['planner']} {d['scene']}: {d['inspected_voxels']}/{d['inspectable_voxels']} voxels ({pct:.1f} %), "
      f"{d['flight_distance_m']} m, oracle {d['oracle_distance_m']} m, {d['captures']} pictures, {d['replans']} replans, "
      f"max iteration {d['compute_s_max_iteration']} s, {d['sim_time_s']} s simulated in {d['wall_time_s']} s")
PY
}
# A copy of the configuration in SRC_DIR, in DIR, with `KEY = VALUE` in its [sitl] section (in
# place of the key's own line, if it has one). Usage: sitl_config_with SRC_DIR DIR KEY VALUE
sitl_config_with() {
  mkdir -p "$2"
  cp "$1/schedule.toml" "$2/"
  sed "/^$3 = /d; s/^\[sitl\]$/[sitl]\n$3 = $4/" "$1/sitl.toml" > "$2/sitl.toml"
  grep -q "^$3 = $4$" "$2/sitl.toml" || fail "no $3 in $2/sitl.toml"
}
json_field() { python3 -c "import json,sys; d=json.loads(open(sys.argv[1]).read().strip().splitlines()[-1]); print(d[sys.argv[2]])" "$1" "$2"; }
case "$case_" in
  lap)
    "$sitl" --scene arch_bridge --planner lap --no-oracle --images none --out "$work/run" --json > "$work/out.txt" 2> "$work/err.txt" || fail "exit $? $(tail -3 $work/err.txt)"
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
  inspect)
    block_stl "$work/block.stl"
    "$sitl" --scene "$work/block.stl" --out "$work/run" --json --max-sim-s 900 > "$work/out.txt" 2> "$work/err.txt" || fail "exit $? $(tail -3 $work/err.txt)"
    for f in result.json path.csv captures.csv coverage.csv faces.csv scene_infrastructure.stl flight.log map.bt detections.json; do
      [ -s "$work/run/$f" ] || fail "missing $f"
    done
    n_img=$(ls "$work/run/images" | wc -l); [ "$n_img" -ge 1 ] || fail "no pictures in images/"
    check_folder "$work/run" 20
    python3 - "$work/run" <<'PY' || exit 1
import json, os, sys
run = sys.argv[1]
d = json.load(open(run + "/result.json"))
dets = json.load(open(run + "/detections.json"))  # valid JSON, one object per defect
assert d["detector"] is True, "the detector did not start"
assert d["detector_pictures"] == d["captures"] and d["pictures_pending"] == 0, d
assert len(dets) == d["detections"], (len(dets), d["detections"])
for x in dets:
    assert os.path.exists(run + "/" + x["crop"]), x["crop"]
    assert x["face"] in ["+x", "-x", "+y", "-y", "+z", "-z"] and 0 < x["confidence"] <= 1, x
print(f"PASS detector: {d['detections']} defects on {d['detector_pictures']} pictures, crack recall {d['crack_recall']}, "
      f"{d['false_positives_per_image']} false positives per picture")
PY
    ;;
  sunken)
    # A mesh whose ground (its lowest point) is below z = 0: the map's ground is the scene's, so
    # the block's faces below 0 are mapped as structure and inspected (with the configuration's
    # ground_height_m = 0 they were ground, never inspected).
    block_stl "$work/block.stl" -3.0
    "$sitl" --scene "$work/block.stl" --out "$work/run" --images none --no-oracle --max-sim-s 400 > "$work/out.txt" 2> "$work/err.txt"
    [ -s "$work/run/result.json" ] || fail "no result.json: $(tail -3 $work/err.txt)"
    grep -q "map.ground_height_m 0.000 -> -2.800 m, the scene's ground" "$work/err.txt" || fail "no ground height note: $(head -3 $work/err.txt)"
    python3 - "$work/run" <<'PY' || exit 1
import csv, json, sys
run = sys.argv[1]
d = json.load(open(run + "/result.json"))
assert abs(d["ground_z_m"] + 2.8) < 1e-3, d["ground_z_m"]
below = {(f["i"], f["j"], f["k"]) for f in csv.DictReader(open(run + "/faces.csv")) if int(f["k"]) < 0}
done = {(f["i"], f["j"], f["k"]) for f in csv.DictReader(open(run + "/faces.csv")) if int(f["k"]) < 0 and f["inspected"] == "1"}
assert below and len(done) >= len(below) // 2, f"{len(done)} of the {len(below)} voxels below z = 0 inspected"
print(f"PASS sunken block: {len(done)} of {len(below)} voxels below z = 0 inspected, {d['inspected_voxels']}/{d['inspectable_voxels']} in all")
PY
    ;;
  oracle)
    block_stl "$work/block.stl"
    "$sitl" --scene "$work/block.stl" --planner oracle --images none --out "$work/run" --json > "$work/out.txt" 2> "$work/err.txt" || fail "exit $? $(tail -3 $work/err.txt)"
    check_folder "$work/run" 80
    ;;
  determinism)
    block_stl "$work/block.stl"
    for k in a b; do
      "$sitl" --scene "$work/block.stl" --seed 3 --out "$work/$k" --json --max-sim-s 40 --images none > "$work/$k.txt" 2>/dev/null
      rc=$?; [ $rc -le 1 ] || fail "run $k exit $rc"
    done
    a=$(json_field "$work/a.txt" log_sha256); b=$(json_field "$work/b.txt" log_sha256)
    [ -n "$a" ] && [ "$a" = "$b" ] || fail "log_sha256 differs: $a vs $b"
    cmp -s "$work/a/flight.log" "$work/b/flight.log" || fail "flight.log differs"
    [ "$a" = "$(sha256sum "$work/a/flight.log" | cut -d' ' -f1)" ] || fail "log_sha256 is not sha256(flight.log)"
    echo "PASS determinism $a"
    ;;
  hour)
    # sitl.lidar_clock_start_s: the VLP-16 stamps µs past the top of the hour and starts again at 0
    # there. With its clock 10 s before the hour the flight must be the one without a wrap: the
    # same path, the same map (before the receiver reported its newest firing on the scans' scale,
    # the pose offset reset twice a poll past the hour and the map grew phantom structure).
    src_config=${4:?hour needs the source config directory}
    block_stl "$work/block.stl"
    for v in 0 3590; do
      sitl_config_with "$src_config" "$work/c$v" lidar_clock_start_s $v
      "$sitl" --scene "$work/block.stl" --config "$work/c$v/sitl.toml" --no-oracle --images none \
              --max-sim-s 120 --out "$work/r$v" --json > "$work/r$v.txt" 2> "$work/r$v.err"
      [ -s "$work/r$v/result.json" ] || fail "clock $v: no result.json: $(tail -3 $work/r$v.err)"
    done
    python3 - "$work" <<'PY' || exit 1
import json, sys
w = sys.argv[1]
r0, r1 = (json.load(open(f"{w}/r{v}/result.json")) for v in (0, 3590))
assert (r0["lidar_clock_start_s"], r1["lidar_clock_start_s"]) == (0, 3590), "result.json does not say the clock"
assert r1["sim_time_s"] > 20, "the run ended before the hour"
for k in ["map_infrastructure_voxels", "inspected_voxels", "captures", "flight_distance_m", "sensor_pose_samples"]:
    assert r0[k] == r1[k], f"{k}: {r0[k]} without the wrap, {r1[k]} across it"
assert r1["sensor_attitude_error_p99_deg"] < 0.25 and r1["sensor_position_error_max_m"] < 0.1, (
    r1["sensor_attitude_error_p99_deg"], r1["sensor_position_error_max_m"])
assert open(f"{w}/r0/path.csv").read() == open(f"{w}/r3590/path.csv").read(), "the path differs across the hour"
print(f"PASS hour: {r1['map_infrastructure_voxels']} infrastructure voxels mapped and {r1['inspected_voxels']} inspected "
      f"with and without the wrap 10 s in, attitude error p99 {r1['sensor_attitude_error_p99_deg']} deg")
PY
    ;;
  stride)
    # sitl.lidar_revolution_stride: the runner casts one revolution in N and the packets keep the
    # sensor's spacing (754 a second in strongest-return mode), so N = 1 and N = 3 send 3:1.
    src_config=${4:?stride needs the source config directory}
    for n in 1 3; do
      sitl_config_with "$src_config" "$work/c$n" lidar_revolution_stride $n
      "$sitl" --scene arch_bridge --planner lap --config "$work/c$n/sitl.toml" --no-oracle --images none \
              --max-sim-s 12 --out "$work/r$n" --json > "$work/r$n.txt" 2> "$work/r$n.err"
      [ -s "$work/r$n/result.json" ] || fail "stride $n: no result.json: $(tail -3 $work/r$n.err)"
    done
    python3 - "$work" <<'PY' || exit 1
import json, sys
w = sys.argv[1]
r1, r3 = (json.load(open(f"{w}/r{n}/result.json")) for n in (1, 3))
per_s = [r["lidar_packets"] / r["sim_time_s"] for r in (r1, r3)]
assert abs(per_s[0] - 754) < 15, per_s
assert abs(per_s[0] / per_s[1] - 3) < 0.35, per_s
assert (r1["lidar_revolution_stride"], r3["lidar_revolution_stride"]) == (1, 3), "result.json does not say the stride"
assert r3["map_infrastructure_voxels"] > 0, "nothing mapped at stride 3"
print(f"PASS stride: {per_s[0]:.0f} and {per_s[1]:.0f} packets a second at strides 1 and 3")
PY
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
    expect2 planner --scene arch_bridge --planner nope
    grep -q "unknown planner 'nope'" "$work/planner.err" || fail "planner message"
    expect2 images --scene arch_bridge --images some
    # A configuration copied without the models folder beside it: the detector's model is not
    # there, the flight goes on without it and says why (stderr and result.json).
    src_config=${4:?config dir}
    sitl_config_with "$src_config" "$work/nomodel" lidar_revolution_stride 2
    block_stl "$work/block.stl"
    "$sitl" --scene "$work/block.stl" --config "$work/nomodel/sitl.toml" --out "$work/nm" --json --no-oracle --max-sim-s 2 > "$work/nm.out" 2> "$work/nm.err"
    grep -q "^\[sitl\] crack detector off: cannot open .*crackdet-v1.gcm.*(the flight goes on without it)$" "$work/nm.err" || fail "no detector-off line: $(head -2 $work/nm.err)"
    [ "$(json_field "$work/nm.out" detector)" = "False" ] || fail "detector on without its model"
    json_field "$work/nm.out" detector_off_reason | grep -q "cannot open" || fail "no detector_off_reason in result.json"
    echo "  no model: $(grep -m1 'crack detector off' $work/nm.err)"
    echo "PASS refused"
    ;;
  *) fail "unknown case $case_" ;;
esac
