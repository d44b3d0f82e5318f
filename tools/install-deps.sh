#!/usr/bin/env bash
# Installs every Debian package hmc needs to build, test and run. Idempotent: when all
# packages are present it changes nothing and does not touch the network.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake pkg-config git ca-certificates
  # libraries
  libopencv-dev libeigen3-dev libtbb-dev libspdlog-dev libfmt-dev libyaml-cpp-dev
  libcli11-dev nlohmann-json3-dev libaravis-dev aravis-tools libusb-1.0-0-dev libzstd-dev
  # the --http live view's server, and the browser its test drives
  libcpp-httplib-dev chromium curl
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev liborocos-bfl-dev
  umockdev libumockdev-dev iproute2 util-linux procps python3 python3-scipy python3-numpy
  python3-yaml python3-jsonschema
  # tools/fuzz.sh: the libFuzzer targets of fuzz/ (clang with its sanitizer and fuzzer runtimes)
  clang libclang-rt-14-dev
  # tools/ci-under-load.sh: the whole ctest beside a CPU hog
  stress-ng
  # tools/plot-benchmark.py and tools/plot-study.py
  python3-matplotlib
  # data: Viola-Jones cascades and OpenCV's real example images
  opencv-data opencv-doc
  # the .deb: CPack's dpkg-shlibdeps (dpkg-dev), and tools/check-deb.sh's bookworm chroot
  dpkg-dev debootstrap
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "install-deps: missing packages: ${missing[*]}" >&2
  echo "install-deps: run as root (or with sudo) to install them" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
