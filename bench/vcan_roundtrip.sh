#!/usr/bin/env bash
# Benchmark: plant⇄ecu round trips per second on vcan (lockstep, one round trip per control step)
# against a raw-socket ping-pong (bench/vcan_pingpong.cpp) in the same tools/vcan-vm session.
#
# Usage: bench/vcan_roundtrip.sh [--cycle ECE15|FILE] [--count N]
# Prints both rates and their ratio (target >= 0.5, docs/PERFORMANCE.md "vcan round trips").
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${HHV_BIN:-$here/build/bin}
cycle=ECE15
count=3000
inside=0
while [ $# -gt 0 ]; do
  case "$1" in
    --cycle) cycle=${2:?--cycle needs a value}; shift 2 ;;
    --count) count=${2:?--count needs a value}; shift 2 ;;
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
  exec "$here/tools/vcan-vm" --timeout 900 -- "$0" --inside --cycle "$cycle" --count "$count"
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The loop under each scheduler of the lockstep mode (--scheduler: batch is the default).
loop() {
  "$bin/hhv" ecu --bus vcan0 --idle-timeout-s 30 --json --scheduler "$1" > "$work/ecu-$1.json" &
  local ecu=$!
  sleep 1
  "$bin/hhv" plant --bus vcan0 --cycle "$cycle" --ecu-timeout-ms 2000 --wait-ecu-s 30 --json \
    --no-baseline --no-progress --scheduler "$1" > "$work/plant-$1.json"
  wait "$ecu"
}
"$bin/vcan_pingpong" --bus vcan0 --count "$count" --json > "$work/ping1.json"
loop batch
loop normal
"$bin/vcan_pingpong" --bus vcan0 --count "$count" --json > "$work/ping2.json"

python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
ping = [json.load(open(f"{w}/ping{i}.json")) for i in (1, 2)]
ping_rate = sum(p["round_trips_per_s"] for p in ping) / 2
print(f"raw ping-pong   {ping[0]['round_trips_per_s']:.0f} and {ping[1]['round_trips_per_s']:.0f} "
      f"round trips/s ({ping[0]['round_trips']} each, before and after the loops)")
for scheduler in ("batch", "normal"):
    plant = json.load(open(f"{w}/plant-{scheduler}.json"))
    if plant["plant_bus"]["command_timeouts"]:
        sys.exit(f"vcan_roundtrip.sh: error: the ECU missed steps under --scheduler {scheduler} "
                 "(command_timeouts > 0): not a clean run")
    loop_rate = plant["steps"] / plant["wall_s"]
    print(f"plant<->ecu     {loop_rate:.0f} steps/s = round trips/s, --scheduler {scheduler} "
          f"({plant['scheduler']}): {plant['steps']} steps of {plant['cycle']} in "
          f"{plant['wall_s']:.2f} s, ratio {loop_rate / ping_rate:.2f} (target >= 0.5), real time "
          f"{plant['duration_s'] / plant['wall_s']:.2f}x")
PY
