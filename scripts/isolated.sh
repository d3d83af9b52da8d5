#!/usr/bin/env bash
# Run a command in the workspace environment inside a private network namespace with only
# loopback up, localhost-only ROS discovery and a ROS_DOMAIN_ID of its own:
#   scripts/isolated.sh COMMAND [ARG...]
# Every make target that starts ROS processes goes through this script. Already inside
# such a namespace (RW_ISOLATED=1), it just runs the command.
#   ROS_DOMAIN_ID=N   use this domain instead of a random one (0..101)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ $# -eq 0 ]]; then echo "usage: scripts/isolated.sh COMMAND [ARG...]" >&2; exit 2; fi
if [[ "${RW_ISOLATED:-0}" == 1 ]]; then
  exec "$@"
fi
command -v unshare >/dev/null && command -v ip >/dev/null || {
  echo "isolated.sh: needs unshare (util-linux) and ip (iproute2); apt-get install util-linux iproute2" >&2; exit 2; }
export RW_ISOLATED=1
export RW_DISCOVERY=localhost
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 101) + 1 ))}"
# shellcheck source=/dev/null
set +u; source "$ROOT/scripts/env.sh"; set -u
# --mount: a private /dev/shm as well. Fast DDS's shared-memory transport names its files
# there by domain and participant (fastrtps_port<N>), which a network namespace does not
# separate: two isolated runs that drew the same domain would share ports, and the files
# of a killed process stay behind. The tmpfs goes away with the namespace.
exec unshare --net --mount --propagation private -- bash -c '
  if ! mount -t tmpfs -o mode=1777 rw_shm /dev/shm 2>/dev/null; then
    echo "isolated.sh: could not mount a private /dev/shm; sharing the host'"'"'s" >&2
  fi
  ip link set lo up
  if [[ "$(ip -o link show | grep -vc " lo:")" != 0 ]]; then
    echo "isolated.sh: interfaces other than lo in the namespace; refusing to run" >&2; exit 3
  fi
  exec "$@"' isolated "$@"
