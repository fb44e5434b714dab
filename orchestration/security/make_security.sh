#!/usr/bin/env bash
# make_security.sh OUT_DIR [--strict]
#
# Creates the DDS Security material of a trustfly deployment (Fast DDS built-in plugins
# DDS:Auth:PKI-DH, DDS:Access:Permissions, DDS:Crypto:AES-GCM-GMAC) with openssl only, no network:
#
#   OUT_DIR/ca/                 the test CA (ECDSA prime256v1): ca.cert.pem, ca.key.pem
#   OUT_DIR/rogue_ca/           a second, unrelated CA (signs the "intruder" only)
#   OUT_DIR/governance.xml      the domain governance (plain text, for reading)
#   OUT_DIR/<identity>/         one folder per identity, laid out like a ROS 2 sros2 enclave:
#       identity_ca.cert.pem    CA that authenticates peers
#       cert.pem, key.pem       this identity's certificate and private key (key mode 0600)
#       permissions_ca.cert.pem CA that signed the governance and permissions documents
#       governance.p7s          the governance document, S/MIME-signed
#       permissions.p7s         this identity's permissions (one grant), S/MIME-signed
#       permissions.xml         the same permissions, plain text
#
# Identities: the five services (sim, perception, trust, planner, operator), "bridge" (the
# Foxglove bridge: reads the ROS-facing topics; publishes rt/cmd_vel, which it does only when
# started to let clients publish), "record" (the recorder: reads the ROS-facing topics, publishes
# nothing), "teleop" (a ROS 2 pilot that may publish rt/cmd_vel only), and two test participants: "observer" (right CA, may
# subscribe to everything, publish nothing) and "intruder" (signed by rogue_ca; its own documents
# grant it everything, but no trustfly participant trusts its CA).
#
# Governance: authentication required (allow_unauthenticated_participants=false, join access
# control on), discovery and liveliness protection ENCRYPT, read/write access control on every
# topic, topic metadata + data ENCRYPT -- except the two bulk zero-copy topics
# (rt/trustfly/local_esdf, rt/trustfly/depth_cloud), which stay authenticated and access-controlled
# but unencrypted: Fast DDS 2.9 turns data sharing (zero-copy) off for any endpoint whose
# submessages or payload are protected, and for every endpoint when rtps_protection_kind is not
# NONE. So rtps_protection_kind is NONE by default. --strict sets rtps_protection_kind=ENCRYPT and
# encrypts the bulk topics too (no zero-copy anywhere; see docs/security.md for the cost).
#
# Idempotent: an existing CA, keys and certificates that are still valid for a day are kept (so
# running participants stay valid); documents are rewritten and re-signed on every run.
set -euo pipefail -o noglob  # noglob: "*" below is a DDS topic expression, not a file glob

usage() { echo "usage: $0 OUT_DIR [--strict]" >&2; exit 2; }
[[ $# -ge 1 ]] || usage
OUT=$1
STRICT=0
[[ $# -ge 2 ]] && { [[ $2 == --strict ]] || usage; STRICT=1; }
command -v openssl >/dev/null || { echo "make_security.sh: openssl not found" >&2; exit 1; }

DAYS=365
# Permissions validity: from yesterday (clock skew) to DAYS days from now, UTC.
NOT_BEFORE=$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)
NOT_AFTER=$(date -u -d "+${DAYS} days" +%Y-%m-%dT%H:%M:%S)
# DDS domain ids the documents cover (ROS 2's range).
DOMAIN_MIN=0
DOMAIN_MAX=232

mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
umask 077

# Copies stdin to stdout with builtins only (a heredoc through cat is a fork per document).
emit() { local line; while IFS= read -r line; do printf '%s\n' "$line"; done; }

# ---- certificate authorities -------------------------------------------------------------
# make_ca DIR CN
make_ca() {
  local dir=$1 cn=$2
  mkdir -p "$dir"
  if [[ -s $dir/ca.key.pem && -s $dir/ca.cert.pem ]] &&
     openssl x509 -in "$dir/ca.cert.pem" -noout -checkend $((DAYS * 43200)) >/dev/null 2>&1; then
    return
  fi
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
    -keyout "$dir/ca.key.pem" -sha256 -days $((DAYS + 1)) -subj "/C=XX/O=trustfly/CN=$cn" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -out "$dir/ca.cert.pem" 2>/dev/null
}

# ---- identities --------------------------------------------------------------------------
# make_identity NAME CA_DIR: key + certificate "CN=<NAME>,O=trustfly,C=XX" signed by CA_DIR.
make_identity() {
  local name=$1 ca=$2 dir=$OUT/$1
  mkdir -p "$dir"
  # Kept when it still verifies against this CA (which checks its validity dates too).
  if ! [[ -s $dir/key.pem && -s $dir/cert.pem ]] ||
     ! openssl verify -CAfile "$ca/ca.cert.pem" "$dir/cert.pem" >/dev/null 2>&1; then
    # One openssl call: new P-256 key, CSR and the CA's signature (OpenSSL >= 3.0 `req -CA`).
    openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
      -keyout "$dir/key.pem" -subj "/C=XX/O=trustfly/CN=$name" \
      -CA "$ca/ca.cert.pem" -CAkey "$ca/ca.key.pem" -days "$DAYS" -sha256 \
      -addext "basicConstraints=critical,CA:FALSE" \
      -addext "keyUsage=critical,digitalSignature,keyAgreement" \
      -out "$dir/cert.pem" 2>/dev/null
  fi
  # Builtins instead of cp: this script runs on loaded machines where every fork counts.
  local ca_pem
  ca_pem=$(<"$ca/ca.cert.pem")
  printf '%s\n' "$ca_pem" >"$dir/identity_ca.cert.pem"
  printf '%s\n' "$ca_pem" >"$dir/permissions_ca.cert.pem"
}

# sign_doc IN OUT CA_DIR: S/MIME signature (clear text, as the DDS Security spec expects).
sign_doc() {
  openssl smime -sign -in "$1" -text -out "$2" -signer "$3/ca.cert.pem" -inkey "$3/ca.key.pem"
}

# ---- governance --------------------------------------------------------------------------
topic_rule() {  # topic_rule EXPRESSION PROTECTION_KIND
  emit <<EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$2</data_protection_kind>
        </topic_rule>
EOF
}

write_governance() {
  local rtps=NONE bulk=NONE
  if [[ $STRICT == 1 ]]; then rtps=ENCRYPT; bulk=ENCRYPT; fi
  emit <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- trustfly DDS Security governance, made by orchestration/security/make_security.sh
     ($( [[ $STRICT == 1 ]] && echo strict || echo default ) variant). First matching topic rule wins. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>$DOMAIN_MIN</min><max>$DOMAIN_MAX</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <!-- NONE keeps data sharing (zero-copy) possible: any other value turns it off for every
           endpoint in Fast DDS 2.9. The per-topic rules below encrypt every non-bulk topic. -->
      <rtps_protection_kind>$rtps</rtps_protection_kind>
      <topic_access_rules>
        <!-- bulk zero-copy topics: authenticated and access-controlled, not encrypted -->
$(topic_rule rt/trustfly/local_esdf "$bulk")
$(topic_rule rt/trustfly/depth_cloud "$bulk")
        <!-- everything else: encrypted submessages and payloads -->
$(topic_rule '*' ENCRYPT)
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}

# ---- permissions -------------------------------------------------------------------------
# Topic names: common/dds/include/trustfly/dds/topics.hpp (`trustfly-topics --markdown`).
# "publish;subscribe" per identity, topics separated by spaces; "*" = every topic.
declare -A GRANTS=(
  [sim]="rt/clock rt/trustfly/vehicle_state rt/trustfly/depth_cloud rt/trustfly/collision rt/trustfly/world rt/trustfly/odom rt/tf rt/trustfly/forest;rt/trustfly/trajectory rt/trustfly/planner_status rt/trustfly/trust_state"
  [perception]="rt/trustfly/local_esdf rt/trustfly/occupancy rt/trustfly/cloud rt/trustfly/esdf_slice;rt/trustfly/depth_cloud rt/trustfly/vehicle_state rt/clock"
  [trust]="rt/trustfly/trust_state rt/trustfly/trust;rt/trustfly/local_esdf rt/trustfly/vehicle_state rt/clock"
  [planner]="rt/trustfly/trajectory rt/trustfly/planner_status rt/trustfly/planned_path rt/trustfly/candidate_paths;rt/trustfly/vehicle_state rt/trustfly/operator_input rt/trustfly/trust_state rt/trustfly/local_esdf rt/clock"
  [operator]="rt/trustfly/operator_input;rt/trustfly/world rt/cmd_vel rt/trustfly/vehicle_state rt/clock"
  [bridge]="rt/cmd_vel;rt/clock rt/tf rt/trustfly/odom rt/trustfly/trust rt/trustfly/planned_path rt/trustfly/candidate_paths rt/trustfly/forest rt/trustfly/occupancy rt/trustfly/cloud rt/trustfly/esdf_slice"
  [record]=";rt/clock rt/tf rt/trustfly/odom rt/trustfly/trust rt/trustfly/planned_path rt/trustfly/candidate_paths rt/trustfly/forest rt/trustfly/occupancy rt/trustfly/cloud rt/trustfly/esdf_slice"
  [teleop]="rt/cmd_vel;rt/clock"
  [observer]=";*"
  [intruder]="*;*"
)

topics_xml() {  # topics_xml "a b c"
  local t
  echo "          <topics>"
  for t in $1; do echo "            <topic>$t</topic>"; done
  echo "          </topics>"
}

write_permissions() {  # write_permissions NAME
  local name=$1 pub=${GRANTS[$1]%%;*} sub=${GRANTS[$1]#*;}
  emit <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- trustfly DDS Security permissions of '$name', made by orchestration/security/make_security.sh -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="trustfly_$name">
      <subject_name>CN=$name,O=trustfly,C=XX</subject_name>
      <validity>
        <not_before>$NOT_BEFORE</not_before>
        <not_after>$NOT_AFTER</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>$DOMAIN_MIN</min><max>$DOMAIN_MAX</max></id_range>
        </domains>
EOF
  if [[ -n $pub ]]; then
    echo "        <publish>"; topics_xml "$pub"; echo "        </publish>"
  fi
  if [[ -n $sub ]]; then
    echo "        <subscribe>"; topics_xml "$sub"; echo "        </subscribe>"
  fi
  emit <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

# ---- assemble ----------------------------------------------------------------------------
make_ca "$OUT/ca" "trustfly test CA"
make_ca "$OUT/rogue_ca" "rogue CA"
write_governance >"$OUT/governance.xml"
sign_doc "$OUT/governance.xml" "$OUT/governance.p7s" "$OUT/ca"
sign_doc "$OUT/governance.xml" "$OUT/rogue_ca/governance.p7s" "$OUT/rogue_ca"
for name in sim perception trust planner operator bridge record teleop observer intruder; do
  ca=$OUT/ca
  gov=$OUT/governance.p7s
  if [[ $name == intruder ]]; then ca=$OUT/rogue_ca; gov=$OUT/rogue_ca/governance.p7s; fi
  make_identity "$name" "$ca"
  gov_p7s=$(<"$gov")
  printf '%s\n' "$gov_p7s" >"$OUT/$name/governance.p7s"
  write_permissions "$name" >"$OUT/$name/permissions.xml"
  sign_doc "$OUT/$name/permissions.xml" "$OUT/$name/permissions.p7s" "$ca"
done
echo "make_security.sh: DDS Security material in $OUT ($( [[ $STRICT == 1 ]] && echo strict || echo default ) governance)"
