#!/usr/bin/env bash
# Benchmark: plant⇄ecu round trips per second on vcan (lockstep, one round trip per control step)
# against a raw-socket ping-pong (bench/vcan_pingpong.cpp) in the same tools/vcan-vm session.
#
# Usage: bench/vcan_roundtrip.sh [--cycle ECE15|FILE] [--count N] [--wrap CMD]
# Prints both rates and their ratio (target >= 0.5, docs/PERFORMANCE.md "vcan round trips").
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${HHV_BIN:-$here/build/bin}
cycle=ECE15
count=3000
inside=0
wrap=""  # --wrap CMD: a command both hhv processes run under, e.g. "chrt --batch 0"
while [ $# -gt 0 ]; do
  case "$1" in
    --cycle) cycle=${2:?--cycle needs a value}; shift 2 ;;
    --count) count=${2:?--count needs a value}; shift 2 ;;
    --wrap) wrap=${2?--wrap needs a value}; shift 2 ;;
    --inside) inside=1; shift ;;
    *) echo "vcan_roundtrip.sh: error: unknown argument '$1' (usage: $0 [--cycle C] [--count N])" >&2
       exit 2 ;;
  esac
done
for program in hhv vcan_pingpong; do
  if [ ! -x "$bin/$program" ]; then
    echo "vcan_roundtrip.sh: error: $bin/$program is not built: run 'cmake --build --preset default'" >&2
    exit 1
  fi
done
if [ "$inside" = 0 ]; then
  # One VM boot (or natively where vcan0 exists): everything below runs in the same session.
  exec "$here/tools/vcan-vm" --timeout 900 -- "$0" --inside --cycle "$cycle" --count "$count" \
    --wrap "$wrap"
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
field() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$@"; }

"$bin/vcan_pingpong" --bus vcan0 --count "$count" --json > "$work/ping1.json"
$wrap "$bin/hhv" ecu --bus vcan0 --idle-timeout-s 30 --json > "$work/ecu.json" &
ecu=$!
sleep 1
$wrap "$bin/hhv" plant --bus vcan0 --cycle "$cycle" --ecu-timeout-ms 2000 --wait-ecu-s 30 --json \
  --no-baseline --no-progress > "$work/plant.json"
wait "$ecu"
"$bin/vcan_pingpong" --bus vcan0 --count "$count" --json > "$work/ping2.json"

python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
ping = [json.load(open(f"{w}/ping{i}.json")) for i in (1, 2)]
plant = json.load(open(f"{w}/plant.json"))
if plant["plant_bus"]["command_timeouts"]:
    sys.exit("vcan_roundtrip.sh: error: the ECU missed steps (command_timeouts > 0): not a clean run")
ping_rate = sum(p["round_trips_per_s"] for p in ping) / 2
loop_rate = plant["steps"] / plant["wall_s"]
print(f"raw ping-pong   {ping[0]['round_trips_per_s']:.0f} and {ping[1]['round_trips_per_s']:.0f} "
      f"round trips/s ({ping[0]['round_trips']} each, before and after)")
print(f"plant<->ecu     {loop_rate:.0f} steps/s = round trips/s ({plant['steps']} steps of "
      f"{plant['cycle']} in {plant['wall_s']:.2f} s, lockstep, 5 frames out + 2 back per step)")
print(f"ratio           {loop_rate / ping_rate:.2f} (target >= 0.5)")
print(f"real time       {plant['duration_s'] / plant['wall_s']:.2f}x ({plant['duration_s']:.0f} s of "
      f"{plant['cycle']} in {plant['wall_s']:.1f} s of wall time, lockstep on vcan0)")
PY
