#!/usr/bin/env bash
# Everything a fresh Debian machine needs, idempotent: Debian packages, a virtualenv, the project in it.
set -euo pipefail
cd "$(dirname "$0")/.."

# Offscreen rendering: EGL (MUJOCO_GL=egl) with Mesa's software drivers, OSMesa as the fallback;
# the service's Redis and PostgreSQL for the integration tests and deployments-on-one-machine;
# headless Chromium for the dashboard check.
APT_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 redis-server postgresql chromium)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup: installing Debian packages: ${missing[*]}"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

python=${PYTHON:-python3.11}
command -v "$python" >/dev/null 2>&1 || python=python3
[ -x .venv/bin/python ] || "$python" -m venv .venv
stamp=".venv/.installed-$(sha256sum pyproject.toml | cut -c1-16)"
if [ ! -f "$stamp" ]; then
  echo "setup: installing the project into .venv"
  .venv/bin/pip install -q --disable-pip-version-check -e '.[test]'
  rm -f .venv/.installed-*
  touch "$stamp"
fi
