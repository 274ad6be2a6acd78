#!/usr/bin/env bash
# Installs the Debian packages stereobs needs, only those that are missing. The report and the
# Python module use Debian's /usr/bin/python3 with its numpy, matplotlib, pybind11 and pytest;
# pandas for Results.table(), venv, pip, setuptools and wheel to install the module with pip,
# headless chromium with its driver, selenium and PIL to test the report and the reader study
# as a browser shows them; cpp-httplib for the reader study's web server.
# Runs as root directly, otherwise through sudo. Extra packages may be named as arguments
# (./dev vtk-bench adds VTK and a virtual X server).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libtbb-dev librandom123-dev libhwy-dev libeigen3-dev libboost-math-dev libtomlplusplus-dev nlohmann-json3-dev libcli11-dev
  zlib1g-dev libpng-dev libniftiio-dev libnifti2-dev libgdcm-dev
  libgtest-dev libbenchmark-dev
  python3 python3-numpy python3-matplotlib
  python3-dev python3-pybind11 pybind11-dev python3-pytest python3-nibabel python3-pydicom
  python3-pandas python3-yaml python3-venv python3-pip python3-setuptools python3-wheel
  chromium chromium-driver python3-selenium python3-pil python3-openpyxl
  libopenmpi-dev openmpi-bin
  libcpp-httplib-dev
  "$@"
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

echo "stereobs: installing missing packages: ${missing[*]}"
sudo=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "stereobs: need root or sudo to install ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
