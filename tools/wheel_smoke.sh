#!/usr/bin/env bash
# Build the wheel, install it into a fresh virtual environment and run the shipped scenarios
# from outside the source tree: the project must work installed like any package.
#
#   tools/wheel_smoke.sh WORKDIR        (run from the repository root; WORKDIR is emptied)
#
# The fresh environment sees the current interpreter's installed dependencies (its
# site-packages as a plain path, so an editable install of the project there is not
# loaded); the project itself comes from the wheel. About 10 s on two cores.
set -euo pipefail
ROOT=$(pwd)
WORK=$(realpath -m "$1"); rm -rf "$WORK"; mkdir -p "$WORK"
python -m pip wheel -q --no-deps --no-build-isolation -w "$WORK/dist" "$ROOT"
python -m venv --without-pip "$WORK/venv"
V="$WORK/venv/bin/python"
PURE=$("$V" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
python -c "import sysconfig; p = sysconfig.get_paths(); print(p['purelib']); print(p['platlib'])" > "$PURE/_deps.pth"
python -m pip --python "$V" install -q --no-deps --no-index "$WORK"/dist/*.whl
cd "$WORK"   # outside the source tree: nothing is imported from it
export PATH="$WORK/venv/bin:$PATH"
where=$("$V" -c "import inspect, simcrowd; print(inspect.getfile(simcrowd))")
case "$where" in
  "$WORK/venv/"*) echo "wheel: simcrowd from $where" ;;
  *) echo "wheel: simcrowd imported from $where, not from the wheel's environment" >&2; exit 1 ;;
esac
# every shipped file validates (scenarios, navigation scenarios; plans and suites load)
"$V" - <<'PY'
from simcrowd.scenario import SCENARIOS_DIR, open_scenario
from simcrowd.robustness.checks import load_suite
from simcrowd.robustness.plan import load_plan

files = sorted(SCENARIOS_DIR.rglob("*.yaml"))
assert len(files) >= 15, files
for f in files:
    kind = f.parent.name
    (load_plan if kind == "stress" else load_suite if kind == "checks" else open_scenario)(f)
print(f"wheel: {len(files)} shipped files load from {SCENARIOS_DIR}")
PY
simcrowd validate $(ls "$("$V" -c 'from simcrowd.scenario import SCENARIOS_DIR; print(SCENARIOS_DIR)')"/*.yaml) > validate.txt
simcrowd run campus --duration 2 --out run_campus --no-progress
simcrowd demo --duration 4 --out demo.gif --no-progress > demo.txt
simcrowd check default --check crossing-groups-stay-apart --model baseline:proximity > check.txt
"$V" -c 'import gymnasium as gym, simcrowd; env = gym.make("simcrowd/GroupNav-v0"); env.reset(seed=0)'
echo "wheel: ok"
