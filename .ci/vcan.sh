#!/usr/bin/env bash
# CI step: SocketCAN on a real Linux kernel with vcan0/vcan1 up, inside
# ../shared/tools/vcan-vm (this machine's kernel has no AF_CAN, so outside the
# VM the socketcan tests only skip). Two VM runs, each timed:
#   1. the socketcan tests (pytest marker "socketcan");
#   2. `motoprofile demo --bus socketcan:vcan0` at a small size: 2 customers
#      ride in real time (SocketCAN stamps frames on arrival) one after the
#      other on vcan0, with the fleet service on the VM's loopback; the
#      report must exist afterwards.
# Run from anywhere; exits 0 if both pass, else the first failing status; 0
# with a note when the VM tool is not there (a user's clone without ../shared).
set -euo pipefail
cd "$(dirname "$0")/.."

vm=../shared/tools/vcan-vm
if [ ! -x "$vm" ]; then
  echo "== vcan: skipped: $vm is absent or not executable, so there is no kernel" \
       "with SocketCAN to run the socketcan tests on (they skip in make test)"
  exit 0
fi
if [ ! -x .venv/bin/python ]; then
  echo "== vcan: .venv/bin/python is missing: run 'make test' first (the VM uses the" \
       "repository's .venv)" >&2
  exit 1
fi

# Inside the VM only the work directory is shared and writable (/tmp is empty,
# HOME=/tmp/home), so every file the demo needs or makes lives under .ci-out/
# (ignored by git), by absolute path: the same inside and outside the VM.
work=$PWD/.ci-out
demo_out=$work/vcan-demo
export MOTOPROFILE_CACHE=$work/cache MPLCONFIGDIR=$work/matplotlib
mkdir -p "$work"
rm -rf "$demo_out"

status=0
steps=()
# vm_step NAME TIMEOUT_S COMMAND...: one VM run; records its exit status and elapsed seconds.
vm_step() {
  local name=$1 timeout_s=$2 start rc=0
  shift 2
  echo "== vcan: $name inside $vm (emulated CPU: this takes minutes; timeout $timeout_s s)"
  start=$(date +%s)
  "$vm" --timeout "$timeout_s" -- "$@" || rc=$?
  steps+=("$name: exit status $rc after $(( $(date +%s) - start )) s")
  echo "== vcan: ${steps[-1]}"
  if [ "$status" = 0 ]; then status=$rc; fi
}

# Only the files that hold socketcan tests: under the emulated CPU, collecting
# (importing) the whole of tests/onboard is most of the step's time.
vm_step "socketcan tests" 1500 .venv/bin/python -m pytest -m socketcan \
  tests/onboard/can/test_socketcan.py tests/onboard/can/test_live.py -q -p no:cacheprovider

# The demo's damage-matrix cells and matplotlib's font cache are made here, on
# the fast CPU (seconds), so the VM only reads them; in the VM the cells are
# read without a process pool (--executor serial: the VM has no /dev/shm).
echo "== vcan: demo caches on this machine (damage-matrix cells, matplotlib fonts)"
.venv/bin/motoprofile replay damage-matrix --seeds 1 --quiet -o "$work/matrices-warm" >/dev/null
.venv/bin/python -c "import matplotlib.font_manager"
vm_step "demo on socketcan:vcan0" 1500 env MOTOPROFILE_CACHE="$MOTOPROFILE_CACHE" \
  MPLCONFIGDIR="$MPLCONFIGDIR" .venv/bin/motoprofile demo --bus socketcan:vcan0 \
  --customers 2 --hours 0.01 --seeds 1 --executor serial --out "$demo_out"
if [ -s "$demo_out/report.html" ]; then
  echo "== vcan: demo report: $demo_out/report.html"
else
  echo "== vcan: the demo wrote no $demo_out/report.html" >&2
  if [ "$status" = 0 ]; then status=1; fi
fi

echo "== vcan: summary"
printf '   %s\n' "${steps[@]}"
exit "$status"
