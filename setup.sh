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
# Another apt or dpkg (unattended upgrades, a second set-up) may hold the package locks: wait up to
# 5 minutes rather than fail. DPkg::Lock::Timeout covers dpkg's lock, which install takes; update takes
# the package lists' lock instead, which apt (2.6) does not wait for, so update is tried again.
sudo_cmd=(); [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
apt_get=("${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get -qq -o DPkg::Lock::Timeout=300)
apt_log=$(mktemp)
trap 'rm -f "$apt_log"' EXIT

update_package_lists() {
    local tries=60
    until "${apt_get[@]}" update >"$apt_log" 2>&1; do
        if ! grep -q "Could not get lock /var/lib/apt/lists/lock" "$apt_log" || ((--tries == 0)); then
            cat "$apt_log" >&2; return 1
        fi
        if ((tries == 59)); then echo "setup: waiting for another apt-get update to finish"; fi
        sleep 5
    done
}

if ((${#missing[@]})); then
    echo "setup: installing system packages: ${missing[*]}"
    update_package_lists
    # Its output (dpkg's progress, debconf's notes) only when it fails.
    "${apt_get[@]}" install -y --no-install-recommends "${missing[@]}" >"$apt_log" 2>&1 \
        || { cat "$apt_log" >&2; exit 1; }
fi

python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
# Without the filter, setuptools would end every editable install with a boxed "Editable installation"
# notice (folders named like the package may shadow it); here the one such folder, triadcal/, is the package.
PYTHONWARNINGS="ignore:Editable installation" .venv/bin/python -m pip install -q -e ".[dev]"
echo "setup: done. Start the app with: .venv/bin/triadcal gui --profile sim"
