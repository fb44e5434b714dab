#!/usr/bin/env bash
# Checks that DDS stays on loopback by default. Runs the two-process zero-copy exchange inside a
# namespace with a fake outside interface and counts UDP packets on its far end:
#   localhost-only profile (the default)  -> the exchange passes and ZERO packets leave;
#   vendor default transports (multihost) -> packets DO leave, proving the watch can fail;
#   and the default profile still exchanges with a participant left at vendor defaults.
# usage: loopback_only_test.sh TEST_BINARY
set -uo pipefail
bin=$1
here=$(cd "$(dirname "$0")" && pwd)
netns_run="$here/../../tools/netns_run.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
filter='--gtest_filter=ZeroCopy.TwoProcessesShareLocalEsdfInPlace:Participant.TwoLocalhostParticipantsDiscoverAndExchange'

count() { tcpdump -r "$1" -n 2>/dev/null | wc -l; }

env -u TRUSTFLY_DDS_NETWORK -u TRUSTFLY_DDS_PARTICIPANT_PROFILE \
  "$netns_run" --watch "$work/localhost.pcap" -- "$bin" "$filter" > "$work/localhost.log" 2>&1
rc=$?
if [[ $rc -eq 77 ]]; then echo "SKIP: needs root, ip and tcpdump"; exit 77; fi
leaked=$(count "$work/localhost.pcap")
echo "localhost-only profile: exchange rc=$rc, UDP packets on the outside interface: $leaked"
if [[ $rc -ne 0 ]]; then cat "$work/localhost.log"; fi

# The same exchange with vendor-default transports; a loaded machine may need a second try
# before the first announcements go out while tcpdump is listening.
vendor=0
for attempt in 1 2 3; do
  env -u ROS_LOCALHOST_ONLY TRUSTFLY_DDS_NETWORK=multihost \
    "$netns_run" --watch "$work/vendor.pcap" -- "$bin" "$filter" > "$work/vendor.log" 2>&1
  vendor=$(count "$work/vendor.pcap")
  [[ $vendor -gt 0 ]] && break
done
echo "vendor default transports: UDP packets on the outside interface: $vendor"

# A participant left at vendor defaults (a ROS 2 tool, any default Fast DDS program on the host)
# and trustfly's default profile exchange samples both ways. DISABLED_ in the binary: the vendor
# peer multicasts out of every interface, so it runs only here, inside the namespace.
env -u TRUSTFLY_DDS_NETWORK -u TRUSTFLY_DDS_PARTICIPANT_PROFILE \
  "$netns_run" -- "$bin" --gtest_also_run_disabled_tests \
  --gtest_filter=Participant.DISABLED_ExchangesWithAVendorDefaultParticipantOnTheHost \
  > "$work/vendor_interop.log" 2>&1
interop=$?
echo "vendor-default participant <-> trustfly default profile: rc=$interop"
[[ $interop -eq 0 ]] || cat "$work/vendor_interop.log"

fail=0
[[ $interop -eq 0 ]] || { echo "FAIL: no exchange with a vendor-default participant"; fail=1; }
[[ $rc -eq 0 ]] || { echo "FAIL: exchange did not pass with the localhost-only profile"; fail=1; }
[[ $leaked -eq 0 ]] || { echo "FAIL: $leaked packets left loopback"; tcpdump -r "$work/localhost.pcap" -n | head; fail=1; }
[[ $vendor -gt 0 ]] || { echo "FAIL: the watch saw nothing from vendor defaults (test cannot fail)"; fail=1; }
[[ $fail -eq 0 ]] && echo "loopback-only: 1 passed, 0 failed" || echo "loopback-only: 0 passed, 1 failed"
exit $fail
