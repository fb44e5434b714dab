#!/usr/bin/env bash
# netns_run.sh [--watch PCAP] [--lo-multicast-route] -- COMMAND...
# Runs COMMAND inside a fresh network namespace that has loopback (multicast enabled) plus a fake
# "outside" interface (veth holding the default route, like this machine's eth0) whose far end
# sits in a second namespace. --lo-multicast-route routes 224.0.0.0/4 to lo instead (multicast
# discovery confined to the namespace's loopback). With --watch, every UDP packet
# reaching the far end is captured to PCAP, so a test can prove that nothing left loopback.
# Both namespaces are removed on exit, whatever happens. Needs root, iproute2 and tcpdump.
set -euo pipefail
pcap=""
lo_route=0
while [[ ${1:-} == --* && ${1:-} != -- ]]; do
  case $1 in
    --watch) pcap=$2; shift 2 ;;
    --lo-multicast-route) lo_route=1; shift ;;
    *) echo "netns_run.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ ${1:-} == -- ]] && shift
if [[ $(id -u) -ne 0 ]]; then echo "netns_run.sh: needs root" >&2; exit 77; fi
for tool in ip tcpdump; do
  command -v $tool >/dev/null || { echo "netns_run.sh: $tool missing" >&2; exit 77; }
done

tag="tf$$"
host="${tag}h"; far="${tag}w"
dump_pid=""
cleanup() {
  [[ -n $dump_pid ]] && kill "$dump_pid" 2>/dev/null && wait "$dump_pid" 2>/dev/null || true
  ip netns pids "$host" 2>/dev/null | xargs -r kill -9 2>/dev/null || true
  ip netns del "$host" 2>/dev/null || true
  ip netns del "$far" 2>/dev/null || true
}
trap cleanup EXIT INT TERM

ip netns add "$host"
ip netns add "$far"
ip link add "${tag}o" type veth peer name "${tag}f"
ip link set "${tag}o" netns "$host"
ip link set "${tag}f" netns "$far"
# Test-only addresses (198.18.0.0/15, RFC 2544 benchmarking range) inside our own namespaces.
ip -n "$host" addr add 198.18.0.1/24 dev "${tag}o"
ip -n "$far" addr add 198.18.0.2/24 dev "${tag}f"
ip -n "$host" link set lo up
ip -n "$host" link set lo multicast on
ip -n "$host" link set "${tag}o" up
ip -n "$host" link set "${tag}o" multicast on
ip -n "$far" link set lo up
ip -n "$far" link set "${tag}f" up
ip -n "$host" route add default via 198.18.0.2
if [[ $lo_route -eq 1 ]]; then ip -n "$host" route add 224.0.0.0/4 dev lo; fi

if [[ -n $pcap ]]; then
  ip netns exec "$far" tcpdump -i "${tag}f" -n -U -w "$pcap" udp 2>/dev/null &
  dump_pid=$!
  # Wait until tcpdump has opened the interface and written the pcap header (slow under load).
  for _ in $(seq 100); do
    [[ -s $pcap ]] && break
    sleep 0.05
  done
  sleep 0.3
fi
set +e
ip netns exec "$host" "$@"
rc=$?
set -e
sleep 1
exit $rc
