#!/usr/bin/env bash
# Create (or refresh) the project's virtual environment in .venv with pinned versions and the
# six ROS packages installed editable. Idempotent: when requirements.lock and the package
# manifests are unchanged since the last successful run, it only checks and returns.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
PY="${PYTHON:-python3.11}"
command -v "$PY" >/dev/null 2>&1 || PY=python3
venv="$here/.venv"
pkgs=(ros_ws/src/hydro_msgs_py ros_ws/src/hydro_plants ros_ws/src/hydro_controllers ros_ws/src/hydro_recording ros_ws/src/hydro_identification ros_ws/src/hydro_scenarios)

# iproute2 (ip, tc) for the two-host tests (network namespaces); a system package, installed
# from Debian's packages where it is missing and this is root, else those tests skip
if ! command -v ip >/dev/null 2>&1 || ! command -v tc >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing iproute2 (Debian package)"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq iproute2 \
      || echo "setup: iproute2 could not be installed; the two-host tests will be skipped"
  else
    echo "setup: iproute2 (ip, tc) not found; the two-host tests will be skipped"
  fi
fi

stamp_of() {
  cat requirements.lock "${pkgs[@]/%//setup.py}" "${pkgs[@]/%//package.xml}" | sha256sum | cut -d' ' -f1
}
want="$(stamp_of)"
if [ -x "$venv/bin/python" ] && [ -f "$venv/.hydro-setup" ] && [ "$(cat "$venv/.hydro-setup")" = "$want" ]; then
  echo "setup: .venv is up to date"
  exit 0
fi
if [ ! -x "$venv/bin/python" ]; then
  echo "setup: creating .venv with $("$PY" --version)"
  "$PY" -m venv "$venv"
fi
echo "setup: installing pinned dependencies (requirements.lock)"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.lock
echo "setup: installing hydro packages (editable)"
for p in "${pkgs[@]}"; do
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e "$p"
done
# command-line tools where a shell finds them (nodes stay in lib/<package>/, where ros2 run looks)
for tool in "$venv"/lib/hydro_*/hydro-*; do
  [ -e "$tool" ] && ln -sf "$tool" "$venv/bin/$(basename "$tool")"
done
"$venv/bin/python" -c "import rclpy, hydro_msgs_py, hydro_plants, hydro_controllers, hydro_recording, hydro_identification, hydro_scenarios" 
echo "$want" > "$venv/.hydro-setup"
echo "setup: done ($venv)"
