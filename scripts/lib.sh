# Shared helpers for navbridge's set-up scripts. Source it; do not run it.
#
# NAVBRIDGE_PACKAGES lists every Debian 12 package the build, the tests and the tools need.

NAVBRIDGE_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# ccache hits across clones in different folders (CI clones afresh): paths below the root are
# hashed relative to it, and builds with debug information (the sanitizer and fuzz builds,
# -g) leave the working directory out of the hash, as ccache otherwise puts it in for -g. A
# cached object's debug information may then name another clone's folder as its build folder.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$NAVBRIDGE_ROOT}"
export CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
# The Release, sanitizer and fuzz builds together take about 5 GB of cache: ccache's default
# 5 GB would evict one build's objects to hold the next.
export CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-12G}"

NAVBRIDGE_PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git python3
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libfmt-dev libspdlog-dev libeigen3-dev libyaml-cpp-dev
  zlib1g-dev libassimp-dev libbullet-dev libfcl-dev libccd-dev liboctomap-dev
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  libopencv-dev
  clang clang-format libclang-rt-14-dev
  libopenmpi-dev openmpi-bin libopencv-dev libosmesa6-dev libmeshoptimizer-dev libhdf5-dev
  pybind11-dev python3-dev python3-numpy
  libtorch-dev libsentencepiece-dev libopenblas0-pthread
)

# What only the tests use: headless Chromium loads every report page (tests/cli/report_test.cpp);
# h5py reads the exported HDF5 features as HAMT/DUET do (tests/python/test_features_e2e.py).
NAVBRIDGE_TEST_PACKAGES=(chromium python3-h5py)

log() { printf '\033[1m[navbridge]\033[0m %s\n' "$*" >&2; }

# ensure_packages [test]: installs the packages that are missing (with `test`, the test-only ones
# too). As root it runs apt-get; otherwise it prints the exact command to run and stops.
ensure_packages() {
  local missing=()
  local p
  local wanted=("${NAVBRIDGE_PACKAGES[@]}")
  [ "${1:-}" = test ] && wanted+=("${NAVBRIDGE_TEST_PACKAGES[@]}")
  for p in "${wanted[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    log "missing Debian packages; install them with:"
    echo "sudo apt-get install -y ${missing[*]}"
    exit 1
  fi
  log "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# configure_build DIR BUILD_TYPE [extra cmake args...]: configures (once) and builds into DIR.
configure_build() {
  local dir="$1" type="$2"
  shift 2
  local jobs
  jobs="$(nproc 2>/dev/null || echo 2)"
  cmake -S "$NAVBRIDGE_ROOT" -B "$NAVBRIDGE_ROOT/$dir" -G Ninja -DCMAKE_BUILD_TYPE="$type" "$@" >/dev/null
  log "building $dir ($type)"
  cmake --build "$NAVBRIDGE_ROOT/$dir" -j "$jobs"
}
