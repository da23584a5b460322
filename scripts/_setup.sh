# Shared set-up for scripts/run and scripts/test (sourced, not executed).
# Creates .venv on first use and (re)installs the project when pyproject.toml changed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
EXTRAS="${ROBOJAC_EXTRAS:-}"
PY="${PYTHON:-python3}"
# a venv without pip is what an interrupted or failed `venv` leaves (Debian without python3-venv):
# make it again rather than fail on it at every run
if [ ! -x "$VENV/bin/python" ] || [ ! -x "$VENV/bin/pip" ]; then
  echo "robojac: creating $VENV" >&2
  "$PY" -m venv --clear "$VENV" || {
    echo "robojac: '$PY -m venv' failed; install Python's venv module (Debian/Ubuntu:" \
      "apt-get install python3-venv) and run again" >&2
    exit 1
  }
fi
stamp="$VENV/.robojac-installed-${EXTRAS:-core}"
if [ ! -f "$stamp" ] || [ "$ROOT/pyproject.toml" -nt "$stamp" ]; then
  spec="$ROOT"; [ -n "$EXTRAS" ] && spec="$ROOT[$EXTRAS]"
  echo "robojac: installing $spec into $VENV (first run takes a minute)" >&2
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >&2
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -e "$spec" >&2
  touch "$stamp"
fi
# numba compiles robojac's IK kernel once per machine (minutes: 75-330 s measured on 2 busy
# cores) and caches it on disk: do it now, once after installing and again when the kernel's
# source changed, rather than in a first solve
warm="$VENV/.robojac-ik-compiled"
kernel="$ROOT/robojac/ik/_numba.py"
rules="$ROOT/robojac/ik/damped.py"
if [ ! -f "$warm" ] || [ "$kernel" -nt "$warm" ] || [ "$rules" -nt "$warm" ] || [ "$stamp" -nt "$warm" ]; then
  "$VENV/bin/python" -m robojac.ik._numba >&2 && touch "$warm"
fi
