#!/bin/bash
# DDS Security credentials for the toro-standup stack (Fast DDS built-in plugins PKI-DH,
# Access-Permissions, AES-GCM-GMAC). See README.md in this folder.
#
#   make_security.sh OUTDIR [--protection ENCRYPT|NONE]
#       the CA, the signed governance and, per process of deploy/profiles/toro.yaml and for the
#       operator (toro_topic), a folder OUTDIR/<name>/ with its key, certificate and signed permissions.
#   make_security.sh OUTDIR --identity NAME [--publish T1,T2] [--subscribe T3,...]
#                    [--startdate YYYYMMDDHHMMSSZ --enddate YYYYMMDDHHMMSSZ]
#       one more identity signed by OUTDIR's CA with exactly these topics (tools, tests; an expired
#       certificate with a past --enddate).
#
# Idempotent: keys and certificates are made only when missing; the governance and permissions
# documents are rewritten and re-signed only when their text changed. Exit 0, 2 on bad arguments,
# 1 when openssl fails. The CA key (OUTDIR/ca/key.pem) signs everything: keep it off the robot.
set -euo pipefail

die() { echo "make_security.sh: error: $*" >&2; exit "${2:-2}"; }
command -v openssl > /dev/null || die "openssl is not installed (deploy/install_deps.sh installs it)" 1

[ $# -ge 1 ] || die "usage: make_security.sh OUTDIR [--protection ENCRYPT|NONE] | OUTDIR --identity NAME ..."
out=$1; shift
protection=ENCRYPT identity="" publish="" subscribe="" startdate="" enddate=""
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || die "$1 needs a value"
  case $1 in
    --protection) protection=$2 ;;
    --identity) identity=$2 ;;
    --publish) publish=$2 ;;
    --subscribe) subscribe=$2 ;;
    --startdate) startdate=$2 ;;
    --enddate) enddate=$2 ;;
    *) die "unknown option '$1'" ;;
  esac
  shift 2
done
# SIGN (payload signed, not encrypted) is refused: with Debian's Fast DDS 2.9.1 every reader then fails
# with "Error decoding encoded payload" and the chain never runs (measured; deploy/security/README.md).
case $protection in
  ENCRYPT | NONE) ;;
  SIGN) die "--protection SIGN: Fast DDS 2.9.1 cannot decode SIGN-protected payloads (see README.md); use ENCRYPT or NONE" ;;
  *) die "--protection '$protection': expected ENCRYPT or NONE" ;;
esac
[[ -z $identity || $identity =~ ^[A-Za-z0-9_.-]+$ ]] || die "--identity '$identity': only [A-Za-z0-9_.-]"
if [[ -n $startdate || -n $enddate ]]; then
  [[ $startdate =~ ^[0-9]{14}Z$ && $enddate =~ ^[0-9]{14}Z$ ]] ||
    die "--startdate/--enddate: both needed, as YYYYMMDDHHMMSSZ (UTC)"
fi

# Topics (common/dds/include/toro/dds/types.hpp) each process creates a writer (pub) or reader (sub)
# for: its node's main.cpp, plus common/node's Runtime (every process reads toro/operator_request and
# writes toro/process_health). Only these grants exist: wbc alone may publish toro/joint_command, the
# bridges alone toro/robot_state, the operator alone toro/operator_request.
RS=toro/robot_state GT=toro/ground_truth ES=toro/estimated_state PC=toro/planner_command
MC=toro/motion_command JC=toro/joint_command WS=toro/wbc_status OR=toro/operator_request PH=toro/process_health
ALL="$RS,$GT,$ES,$PC,$MC,$JC,$WS,$OR,$PH"
declare -A PUB SUB
PUB[sim_bridge]="$RS,$GT,$PH"; SUB[sim_bridge]="$JC,$OR"
PUB[hw_bridge]="$RS,$PH"; SUB[hw_bridge]="$JC,$OR"
PUB[drive_emulator]="$GT,$PH"; SUB[drive_emulator]="$OR"
PUB[state_estimator]="$ES,$PH"; SUB[state_estimator]="$RS,$GT,$WS,$OR"
PUB[dcm_planner]="$PC,$PH"; SUB[dcm_planner]="$ES,$OR"
PUB[cam_optimizer]="$MC,$PH"; SUB[cam_optimizer]="$PC,$ES,$OR"
PUB[wbc]="$JC,$WS,$PH"; SUB[wbc]="$ES,$MC,$OR"
# toro_topic: reads everything (list, echo, hz, latency, health), sends operator requests.
PUB[operator]="$OR"; SUB[operator]="$ALL"
STACK="sim_bridge hw_bridge drive_emulator state_estimator dcm_planner cam_optimizer wbc operator"

ca=$out/ca
mkdir -p "$ca/newcerts"
chmod 700 "$ca"
umask 077
[ -f "$ca/index.txt" ] || : > "$ca/index.txt"
[ -f "$ca/serial" ] || echo 1000 > "$ca/serial"
# write_if_changed FILE < text: leaves an unchanged file (and its time stamp) alone.
write_if_changed() {
  cat > "$1.new"
  if cmp -s "$1.new" "$1"; then rm "$1.new"; else mv "$1.new" "$1"; fi
}

write_if_changed "$ca/openssl.cnf" << EOF
[ ca ]
default_ca = toro_ca
[ toro_ca ]
database = $ca/index.txt
new_certs_dir = $ca/newcerts
certificate = $ca/cert.pem
private_key = $ca/key.pem
serial = $ca/serial
default_md = sha256
default_days = 3650
policy = policy_toro
unique_subject = no
email_in_dn = no
[ policy_toro ]
organizationName = match
commonName = supplied
[ req ]
distinguished_name = req_dn
prompt = no
[ req_dn ]
O = toro
CN = toro
EOF

ossl() { openssl "$@" 2> "$ca/openssl.err" || { cat "$ca/openssl.err" >&2; die "openssl $1 failed" 1; }; }

# One CA (ECDSA P-256, the algorithm Fast DDS's PKI-DH and Access-Permissions accept) is both the
# identity CA and the permissions CA.
if [ ! -f "$ca/cert.pem" ]; then
  ossl req -x509 -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 -days 3650 \
    -config "$ca/openssl.cnf" -subj "/O=toro/CN=toro CA" -keyout "$ca/key.pem" -out "$ca/cert.pem"
fi

# sign_if_changed XML P7S: S/MIME (PKCS#7, text) signature by the CA, as Access-Permissions reads it;
# only when the document is newer than its signature.
sign_if_changed() {
  local xml=$1 p7s=$2
  if [ -f "$p7s" ] && [ "$p7s" -nt "$xml" ]; then return; fi
  ossl smime -sign -in "$xml" -text -out "$p7s" -signer "$ca/cert.pem" -inkey "$ca/key.pem"
}

copy_if_changed() { cmp -s "$1" "$2" || cp "$1" "$2"; }

topics_xml() {
  local IFS=,
  for t in $1; do [ -n "$t" ] && printf '            <topic>%s</topic>\n' "$t"; done
}

governance() {
  cat << EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- toro-standup DDS Security governance (deploy/security/make_security.sh): no participant without
     credentials joins; discovery, liveliness and every message are protected; topic payloads: $protection. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>$protection</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}

permissions() {  # NAME PUB SUB
  cat << EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$1">
      <subject_name>CN=$1,O=toro</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-12-31T23:59:59</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
EOF
  [ -n "$2" ] && printf '        <publish>\n          <topics>\n%s\n          </topics>\n        </publish>\n' "$(topics_xml "$2")"
  [ -n "$3" ] && printf '        <subscribe>\n          <topics>\n%s\n          </topics>\n        </subscribe>\n' "$(topics_xml "$3")"
  cat << EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

# make_identity NAME PUB SUB: OUTDIR/NAME/ complete and self-contained (the CA certificate and the
# governance copied in), so that one folder is all a process needs.
make_identity() {
  local name=$1 dir=$out/$1
  mkdir -p "$dir"
  if [ ! -f "$dir/cert.pem" ]; then
    ossl req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 -config "$ca/openssl.cnf" \
      -subj "/O=toro/CN=$name" -keyout "$dir/key.pem" -out "$dir/request.pem"
    local validity=(-days 3650)
    [ -n "$startdate" ] && validity=(-startdate "$startdate" -enddate "$enddate")
    ossl ca -batch -notext -config "$ca/openssl.cnf" "${validity[@]}" -in "$dir/request.pem" -out "$dir/cert.pem"
    rm -f "$dir/request.pem"
  fi
  copy_if_changed "$ca/cert.pem" "$dir/identity_ca.pem"
  copy_if_changed "$ca/cert.pem" "$dir/permissions_ca.pem"
  copy_if_changed "$out/governance.p7s" "$dir/governance.p7s"
  permissions "$name" "$2" "$3" | write_if_changed "$dir/permissions.xml"
  sign_if_changed "$dir/permissions.xml" "$dir/permissions.p7s"
}

umask 022
if [ ! -f "$out/governance.xml" ] || [ -z "$identity" ]; then
  governance | write_if_changed "$out/governance.xml"
  sign_if_changed "$out/governance.xml" "$out/governance.p7s"
fi
umask 077
if [ -n "$identity" ]; then
  make_identity "$identity" "$publish" "$subscribe"
  echo "make_security.sh: identity $identity in $out/$identity"
else
  for name in $STACK; do make_identity "$name" "${PUB[$name]}" "${SUB[$name]}"; done
  echo "make_security.sh: CA, governance ($protection) and identities ($STACK) in $out"
fi
