#!/usr/bin/env bash
# Renders a recorded bag in rviz on a virtual screen (Xvfb) and writes PNG screenshots.
#
#   scripts/screenshots.sh --bag run.bag --out DIR [--times "4 9 14 19 24"] [--name NAME]
#                          [--overview T] [--before] [--config FILE] [--size 1280x800]
#                          [--crop WxH+X+Y] [--sequence-crop WxH+X+Y] [--title TEXT]
#
# Writes into DIR:
#   NAME_before.png          (--before) the scene before any message is played (empty scene)
#   NAME_t<T>.png            one frame per instant T of --times: ROS time of the recording [s]
#                            (simulated time; the plant simulator's clock starts at 1 s)
#   NAME_sequence.png        those frames left to right, each cut to --sequence-crop (default: the
#                            arm and the obstacle's path), labelled "t = T s" (a Fig. 6-like strip)
#   NAME_overview.png        (--overview T) the full view at T with a colour legend
# and prints every written path on stdout, one per line.
#
# Each frame is made by playing the second of the bag that ends at T (rviz keeps the last marker
# of every namespace, so the scene is the recorded one at T) and grabbing the screen with xwd.
# The script starts its own Xvfb (free display chosen by Xvfb -displayfd), its own roscore on a
# free port (so it never disturbs a running system) and rviz, and kills all three on exit.
# Needs the package built and sourced (devel/setup.bash), Xvfb, x11-apps (xwd), imagemagick.
set -euo pipefail
export PATH="/usr/bin:${PATH}"  # Debian's ROS Python (see scripts/common.sh)

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bag="" out="" times="" name="" overview="" before=false size="1280x800" crop="" title=""
sequence_crop="640x700+300+20"
config="${HERE}/../rviz/continuum_navigation.rviz"
window=1.0      # [s] of the bag played before each instant
settle=3.0      # [s] wall time for rviz (software rendering) to draw the new scene
startup=25      # [s] at most for rviz to come up

usage() { sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --bag) bag="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --times) times="$2"; shift 2 ;;
    --name) name="$2"; shift 2 ;;
    --overview) overview="$2"; shift 2 ;;
    --before) before=true; shift ;;
    --config) config="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --crop) crop="$2"; shift 2 ;;
    --sequence-crop) sequence_crop="$2"; shift 2 ;;
    --title) title="$2"; shift 2 ;;
    -h|--help) usage ;;
    *) echo "screenshots.sh: unknown argument '$1'" >&2; usage ;;
  esac
done
[ -n "${bag}" ] && [ -n "${out}" ] || usage
[ -f "${bag}" ] || { echo "screenshots.sh: bag '${bag}' does not exist" >&2; exit 1; }
[ -n "${name}" ] || name="$(basename "${bag}" .bag)"
for tool in Xvfb xwd convert montage roscore rviz rosbag; do
  command -v "${tool}" >/dev/null || { echo "screenshots.sh: '${tool}' not found" >&2; exit 1; }
done
mkdir -p "${out}"
work="$(mktemp -d)"
pids=()

cleanup() {
  local pid
  for pid in "${pids[@]}"; do kill -INT "${pid}" 2>/dev/null || true; done
  sleep 0.5
  for pid in "${pids[@]}"; do kill -KILL "${pid}" 2>/dev/null || true; done
  rm -rf "${work}"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- Virtual screen on a display number Xvfb picks itself (no race with other users).
width="${size%x*}" height="${size#*x}"
Xvfb -displayfd 3 -screen 0 "${width}x${height}x24" -nolisten tcp 3>"${work}/display" \
  >"${work}/xvfb.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -s "${work}/display" ] && break; sleep 0.1; done
[ -s "${work}/display" ] || { cat "${work}/xvfb.log" >&2; echo "Xvfb did not start" >&2; exit 1; }
export DISPLAY=":$(tr -d '[:space:]' <"${work}/display")"
export LIBGL_ALWAYS_SOFTWARE=1

# --- Own ROS master on a free port.
port="$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("",0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://localhost:${port}"
unset ROS_IP || true
export ROS_HOSTNAME=localhost
roscore -p "${port}" >"${work}/roscore.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do rosparam set /use_sim_time true 2>/dev/null && break; sleep 0.2; done
rosparam get /use_sim_time >/dev/null

# --- rviz on the render view only: no docks, no panels, window filling the screen.
/usr/bin/python3 - "${config}" "${work}/screen.rviz" "${width}" "${height}" <<'EOF'
import sys
import yaml
config = yaml.safe_load(open(sys.argv[1]))
config["Panels"] = []
geometry = config.setdefault("Window Geometry", {})
geometry.update({"Hide Left Dock": True, "Hide Right Dock": True, "X": 0, "Y": 0,
                 "Width": int(sys.argv[3]), "Height": int(sys.argv[4])})
for key in ("Displays", "Views", "Time", "Selection", "Tool Properties"):
    geometry.pop(key, None)
yaml.safe_dump(config, open(sys.argv[2], "w"), default_flow_style=False)
EOF
rviz -d "${work}/screen.rviz" --fullscreen >"${work}/rviz.log" 2>&1 &
rviz_pid=$!
pids+=("${rviz_pid}")
for _ in $(seq "${startup}"); do
  rosnode list 2>/dev/null | grep -q '^/rviz' && break
  sleep 1
done
rosnode list 2>/dev/null | grep -q '^/rviz' ||
  { tail -n 30 "${work}/rviz.log" >&2; echo "rviz did not come up" >&2; exit 1; }
sleep 8  # first frames under software rendering

grab() {  # grab PATH: the screen as PNG (optionally cropped)
  kill -0 "${rviz_pid}" 2>/dev/null || { tail -n 30 "${work}/rviz.log" >&2; exit 1; }
  xwd -root -silent >"${work}/screen.xwd"
  if [ -n "${crop}" ]; then
    convert "xwd:${work}/screen.xwd" -crop "${crop}" +repage "$1"
  else
    convert "xwd:${work}/screen.xwd" "$1"
  fi
  echo "$1"
}

bag_start="$(/usr/bin/python3 -c "import rosbag; print(rosbag.Bag('${bag}').get_start_time())")"

play_until() {  # play_until T: the bag's second before ROS time T [s]
  local t="$1" start
  start="$(/usr/bin/python3 -c "print(max(0.0, ${t} - ${window} - ${bag_start}))")"
  "${HERE}/play_bag.py" "${bag}" --quiet --start "${start}" --duration "${window}" \
    --delay 0.05 >"${work}/play.log" 2>&1 &
  pids+=($!)  # cleaned up on exit if interrupted
  wait "$!" || { cat "${work}/play.log" >&2; exit 1; }
  sleep "${settle}"
}

if "${before}"; then grab "${out}/${name}_before.png"; fi

frames=()
for t in ${times}; do
  play_until "${t}"
  grab "${out}/${name}_t${t}.png" >/dev/null
  echo "${out}/${name}_t${t}.png"
  convert "${out}/${name}_t${t}.png" -crop "${sequence_crop}" +repage "${work}/frame_${t}.png"
  frames+=(-label "t = ${t} s" "${work}/frame_${t}.png")
done
if [ "${#frames[@]}" -gt 0 ]; then
  montage "${frames[@]}" -tile "$(( ${#frames[@]} / 3 ))x1" -geometry +6+6 -pointsize 28 -font DejaVu-Sans \
    -background white ${title:+-title "${title}"} "${out}/${name}_sequence.png"
  echo "${out}/${name}_sequence.png"
fi

if [ -n "${overview}" ]; then
  play_until "${overview}"
  grab "${work}/overview.png" >/dev/null
  # Colour legend (the marker colours of src/ros/markers.cpp, docs/visualization.md).
  legend=(
    "#d91f1a:true body (plant)" "#1a59f2:estimated body (EKF)" "#0d0d0d:obstacle"
    "#ffd900:PSPs" "#e600e6:repulsion vector" "#1acc1a:target" "#66bfff:tip covariance"
  )
  draw=() y=30
  for entry in "${legend[@]}"; do
    draw+=(-fill "${entry%%:*}" -draw "rectangle 20,$((y - 16)) 44,$((y + 4))"
           -fill black -annotate "+54+${y}" "${entry#*:}")
    y=$((y + 30))
  done
  convert "${work}/overview.png" -font DejaVu-Sans -pointsize 20 "${draw[@]}" \
    ${title:+-gravity north -pointsize 24 -annotate +0+12 "${title}"} "${out}/${name}_overview.png"
  echo "${out}/${name}_overview.png"
fi
