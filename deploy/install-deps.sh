#!/usr/bin/env bash
# Installs every Debian 12 package armada needs to build, test and run.
# Idempotent and non-interactive: packages already present are left alone.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  libfastrtps-dev fastddsgen fastdds-tools
  libeigen3-dev libopencv-dev libyaml-cpp-dev
  catch2 libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  libzstd-dev zlib1g-dev libsystemd-dev libspnav-dev libblosc-dev libhdf5-dev
  xvfb xdotool chromium fonts-dejavu-core systemd iproute2
  python3 python3-numpy python3-pot python3-onnx python3-zarr python3-h5py python3-zstandard
  # `import armada` for Python policy processes and arm drivers.
  python3-dev pybind11-dev
  # Another vendor's DDS for the interoperability tests: Cyclone DDS and its idlc.
  cyclonedds-dev cyclonedds-tools
  # The learned policy (LibTorch, and python3-torch to load its TorchScript
  # file from Python); OpenBLAS replaces the reference BLAS that LibTorch's
  # and numpy's matrix products would otherwise run on (5x faster inference).
  libtorch-dev python3-torch libopenblas0-openmp
  # The simulated world: MuJoCo, rendered offscreen through EGL on Mesa's
  # software rasteriser (no GPU, no display needed).
  libmujoco-dev libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
)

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
