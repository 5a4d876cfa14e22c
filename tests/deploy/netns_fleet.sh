#!/usr/bin/env bash
# Network namespaces for the multi-host test: hosts r1, r2, site and ops, each
# with one veth link (eth0, 10.231.N.x/24) to a bridge in a switch namespace.
#   netns_fleet.sh up N | down N | cut N HOST | restore N HOST | address N HOST
# Everything lives in namespaces this script creates; nothing touches the host's network.
set -euo pipefail
cmd="$1"; n="$2"
hosts=(r1 r2 site ops)
ns() { echo "armada$n-$1"; }
index_of() { for i in "${!hosts[@]}"; do [ "${hosts[$i]}" = "$1" ] && echo $((i + 10)); done; }
address() { echo "10.231.$n.$(index_of "$1")"; }

case "$cmd" in
  up)
    ip netns add "$(ns sw)"
    ip -n "$(ns sw)" link add br0 type bridge
    ip -n "$(ns sw)" link set br0 up
    for h in "${hosts[@]}"; do
      ip netns add "$(ns "$h")"
      ip link add "v$n$h" type veth peer name "s$n$h"
      ip link set "v$n$h" netns "$(ns "$h")"
      ip link set "s$n$h" netns "$(ns sw)"
      ip -n "$(ns "$h")" link set "v$n$h" name eth0
      ip -n "$(ns "$h")" addr add "$(address "$h")/24" dev eth0
      ip -n "$(ns "$h")" link set eth0 up
      ip -n "$(ns "$h")" link set lo up
      ip -n "$(ns sw)" link set "s$n$h" master br0
      ip -n "$(ns sw)" link set "s$n$h" up
    done
    ;;
  down)
    for h in "${hosts[@]}" sw; do ip netns del "$(ns "$h")" 2>/dev/null || true; done
    ;;
  cut) ip -n "$(ns sw)" link set "s$n$3" down ;;
  restore) ip -n "$(ns sw)" link set "s$n$3" up ;;
  address) address "$3" ;;
  *) echo "netns_fleet.sh: up|down|cut|restore|address" >&2; exit 2 ;;
esac
