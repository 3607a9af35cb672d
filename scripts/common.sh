# Shared set-up for run_demo and run_tests: installs what is missing, builds the package in
# .catkin_ws/ under the repository root. Source it; it defines REPO, WS and the functions below.
set -euo pipefail

REPO="$(cd -P "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${REPO}/.catkin_ws"
# Debian's ROS Python modules live in /usr/bin/python3's path only (see docs/NOTES in README).
export PATH="/usr/bin:${PATH}"

DEBIAN_PACKAGES=(
  build-essential cmake ros-core-dev libtf2-ros-dev libtf2-eigen-dev python3-tf2-ros rviz
  librviz-dev libfcl-dev libeigen3-dev python3-rostest python3-rosbag rosbash libgtest-dev
  libbenchmark-dev libdiagnostic-updater-dev libinteractive-markers-dev libyaml-cpp-dev
  python3-numpy python3-matplotlib python3-yaml xvfb x11-apps imagemagick xauth
  python3-diagnostic-msgs python3-visualization-msgs iproute2 python3-pil xdotool x11-utils
  openssh-server openssh-client python3-paramiko libsensor-msgs-dev python3-sensor-msgs
  clang libclang-rt-14-dev libdynamic-reconfigure-config-init-mutex-dev
  python3-dynamic-reconfigure libnodeletlib-dev libnodeletlib-tools python3-nodelet
)
# clang (14 on Debian 12) builds the fuzz target (scripts/run_fuzz); its libFuzzer, ASan and UBSan
# runtimes are in libclang-rt-14-dev, only recommended by clang.
# openssh-server only provides the sshd binary for test/ros/multimachine.py, which runs its own
# sshd inside a network namespace: the host's ssh service must not start (see install_dependencies).
SSH_SERVER_PACKAGE=openssh-server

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
  if [ "$(id -u)" -ne 0 ]; then
    if ! command -v sudo >/dev/null 2>&1; then
      log "installing Debian packages needs root, and there is no sudo: as root run"
      log "  apt-get update && apt-get install -y --no-install-recommends ${missing[*]}"
      log "then run this command again (it installs nothing when every package is present)"
      return 1
    fi
    sudo=(sudo)
  fi
  # A newly installed openssh-server would start and enable the host's ssh service (port 22 on
  # every interface). invoke-rc.d and deb-systemd-invoke ask /usr/sbin/policy-rc.d first: if
  # there is none, a temporary one denies every start during the install; afterwards the service
  # is disabled (and stopped, should an existing policy have let it start).
  local new_sshd=0 temporary_policy=0
  if [[ " ${missing[*]} " == *" ${SSH_SERVER_PACKAGE} "* ]]; then new_sshd=1; fi
  if [ "${new_sshd}" -eq 1 ] && [ ! -e /usr/sbin/policy-rc.d ]; then
    printf '#!/bin/sh\n# temporary, continuum_navigation scripts/common.sh\nexit 101\n' |
      "${sudo[@]}" tee /usr/sbin/policy-rc.d >/dev/null
    "${sudo[@]}" chmod 755 /usr/sbin/policy-rc.d
    temporary_policy=1
  fi
  local status=0
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq || status=$?
  if [ "${status}" -eq 0 ]; then
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      --no-install-recommends "${missing[@]}" >/dev/null || status=$?
  fi
  if [ "${temporary_policy}" -eq 1 ]; then "${sudo[@]}" rm -f /usr/sbin/policy-rc.d; fi
  if [ "${new_sshd}" -eq 1 ] && [ "${status}" -eq 0 ]; then
    log "${SSH_SERVER_PACKAGE}: disabling the host's ssh service (only the tests' own sshd is used)"
    if [ -d /run/systemd/system ]; then
      "${sudo[@]}" systemctl disable --now ssh.service ssh.socket >/dev/null 2>&1 || true
    else
      "${sudo[@]}" update-rc.d ssh disable >/dev/null 2>&1 || true
      "${sudo[@]}" /etc/init.d/ssh stop >/dev/null 2>&1 || true
    fi
  fi
  return "${status}"
}

# The workspace's copy of the package: one link per top-level entry of the repository. A link to
# the repository itself would put the workspace inside the package, and rosrun (`find -L` over
# the package) would report a file system loop and walk the build tree on every call.
link_package() {
  local package="${WS}/src/continuum_navigation" entry name
  if [ -L "${package}" ]; then rm "${package}"; fi  # the whole-repository link of older versions
  mkdir -p "${package}"
  for entry in "${REPO}"/* "${REPO}"/.clang-format; do
    name="$(basename "${entry}")"
    if [ "${name}" = output ]; then continue; fi
    ln -sfn "../../../${name}" "${package}/${name}"
  done
  # Entries removed from the repository.
  find "${package}" -maxdepth 1 -xtype l -delete
}

build_package() {
  mkdir -p "${WS}/src"
  link_package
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
