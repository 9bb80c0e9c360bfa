#!/usr/bin/env bash
# One-shot set-up on a fresh Debian machine: Qt's system libraries and the tools the tests use
# (socat, Xvfb, a PostgreSQL server for the history tests) where missing, a virtual environment
# in .venv and triadcal installed in it with its dev extra.
set -euo pipefail
cd "$(dirname "$0")"

qt_libs=(libegl1 libgl1 libxkbcommon0 libfontconfig1 libdbus-1-3 libglib2.0-0
         libxcb-icccm4 libxcb-keysyms1 libxcb-cursor0 libxkbcommon-x11-0 libxcb-shape0
         libxcb-render-util0 libxcb-image0 libxcb-randr0 libxcb-xinerama0)
tools=(socat xvfb xauth postgresql)
missing=()
for pkg in "${qt_libs[@]}" "${tools[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
    echo "setup: installing system packages: ${missing[*]}"
    sudo_cmd=(); [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
    "${sudo_cmd[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[dev]"
echo "setup: done. Start the app with: .venv/bin/triadcal gui --profile sim"
