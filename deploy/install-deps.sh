#!/usr/bin/env bash
# Installs the Debian 12 packages armada needs, by what the machine is for:
#
#   install-deps.sh            everything: build, test and run (CI, a developer's machine)
#   install-deps.sh runtime    run an installed armada without windows or LibTorch (a robot PC
#                              whose policy runs in its own process, the site server)
#   install-deps.sh torch      run it with the learned policy in process (LibTorch)
#   install-deps.sh operator   run it with the console's window (an operator workstation)
#   install-deps.sh build      build it (cmake --build) and run what was built
#   install-deps.sh --list SET print the set's packages, install nothing (also the
#                              packages' own sets: torch-only, operator-only, dev-only)
#
# Idempotent and non-interactive: packages already present are left alone.
set -euo pipefail

# What the armada executable and `import armada` load (readelf -d build/bin/armada), with
# MuJoCo's offscreen rendering through EGL on Mesa's software rasteriser, and the tools the
# services use (the armada package's Depends). Neither LibTorch (whose Debian package pulls in
# OpenCV's highgui and Qt) nor a window toolkit: those are modules of their own.
RUNTIME=(
  libfastrtps2.9 libfastcdr1 fastdds-tools libssl3
  libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-dnn406
  libyaml-cpp0.7 libspdlog1.10 libfmt9 libzstd1 zlib1g libsystemd0 libblosc1 libhdf5-103-1
  libmujoco2.2.2 libegl1 libegl-mesa0 libgl1-mesa-dri
  systemd iproute2 python3 python3-numpy
)
# What LibTorch's policy module loads on top, with OpenBLAS (5x faster inference than the
# reference BLAS) (armada-torch).
TORCH=(libtorch1.13 libopenblas0-openmp)
# What the window apps' module loads on top: highgui (Qt) and spacenavd's client (armada-operator).
OPERATOR=(libopencv-highgui406 libspnav0)
# What building against an installed armada needs: find_package(armada)'s dependencies (armada-dev).
DEV=(
  cmake pkg-config libfastrtps-dev libeigen3-dev libopencv-dev nlohmann-json3-dev
  libspdlog-dev libfmt-dev libssl-dev libsystemd-dev
)
# What compiling armada itself needs on top.
BUILD=(
  build-essential fastddsgen libyaml-cpp-dev libcli11-dev
  libzstd-dev zlib1g-dev libspnav-dev libblosc-dev libhdf5-dev
  libtorch-dev libmujoco-dev libegl-dev libgl-dev
  # `import armada` for Python policy processes and arm drivers.
  python3-dev pybind11-dev
)
# What the test suite needs on top: Catch2, the desktop tools the console's and the
# report's tests drive, the Python references (POT, ONNX, zarr, h5py, torch), and another
# vendor's DDS for the interoperability tests (Cyclone DDS and its idlc).
TEST=(
  catch2
  xvfb xdotool chromium fonts-dejavu-core
  python3-pot python3-onnx python3-zarr python3-h5py python3-zstandard python3-torch
  cyclonedds-dev cyclonedds-tools
)

usage() { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; }

list=0
if [ "${1:-}" = "--list" ]; then
  list=1
  shift
fi
case "${1:-all}" in
  runtime) PACKAGES=("${RUNTIME[@]}") ;;
  torch) PACKAGES=("${RUNTIME[@]}" "${TORCH[@]}") ;;
  operator) PACKAGES=("${RUNTIME[@]}" "${OPERATOR[@]}") ;;
  build) PACKAGES=("${RUNTIME[@]}" "${TORCH[@]}" "${OPERATOR[@]}" "${DEV[@]}" "${BUILD[@]}") ;;
  all) PACKAGES=("${RUNTIME[@]}" "${TORCH[@]}" "${OPERATOR[@]}" "${DEV[@]}" "${BUILD[@]}" "${TEST[@]}") ;;
  torch-only) PACKAGES=("${TORCH[@]}") ;;
  operator-only) PACKAGES=("${OPERATOR[@]}") ;;
  dev-only) PACKAGES=("${DEV[@]}") ;;
  -h|--help) usage; exit 0 ;;
  *) echo "install-deps.sh: unknown set '$1' (runtime, torch, operator, build or all)" >&2; usage >&2; exit 2 ;;
esac

if [ "$list" = 1 ]; then
  printf '%s\n' "${PACKAGES[@]}"
  exit 0
fi

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  SUDO="sudo"
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
