# Shared set-up for run_demo and run_tests: installs what is missing, builds the package in
# .catkin_ws/ under the repository root. Source it; it defines REPO, WS and the functions below.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${REPO}/.catkin_ws"
# Debian's ROS Python modules live in /usr/bin/python3's path only (see docs/NOTES in README).
export PATH="/usr/bin:${PATH}"

DEBIAN_PACKAGES=(
  build-essential cmake ros-core-dev libtf2-ros-dev libtf2-eigen-dev python3-tf2-ros rviz
  librviz-dev libfcl-dev libeigen3-dev python3-rostest python3-rosbag rosbash libgtest-dev
  libbenchmark-dev libdiagnostic-updater-dev libinteractive-markers-dev libyaml-cpp-dev
  python3-numpy python3-matplotlib python3-yaml xvfb x11-apps imagemagick xauth
  python3-diagnostic-msgs python3-visualization-msgs iproute2 python3-pil xdotool x11-utils
)

log() { printf '\033[1m[continuum_navigation]\033[0m %s\n' "$*" >&2; }

install_dependencies() {
  local missing=()
  local pkg
  for pkg in "${DEBIAN_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "${pkg}" 2>/dev/null | grep -q "install ok installed" ||
      missing+=("${pkg}")
  done
  if [ "${#missing[@]}" -eq 0 ]; then
    return 0
  fi
  log "installing ${#missing[@]} Debian packages: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then sudo=(sudo); fi
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
}

build_package() {
  mkdir -p "${WS}/src"
  if [ ! -e "${WS}/src/continuum_navigation" ]; then
    ln -s ../.. "${WS}/src/continuum_navigation"
  fi
  log "building in ${WS}"
  (cd "${WS}" && catkin_make -j"$(nproc)" -DCMAKE_BUILD_TYPE=Release \
    -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON "$@" >"${WS}/build.log" 2>&1) || {
    tail -n 60 "${WS}/build.log" >&2
    log "build failed; full log: ${WS}/build.log"
    return 1
  }
  # setup.bash reads unset variables; source it outside of nounset.
  set +u
  # shellcheck disable=SC1091
  source "${WS}/devel/setup.bash"
  set -u
}
