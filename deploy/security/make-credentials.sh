#!/usr/bin/env bash
# DDS Security credentials for an armada fleet, with plain openssl:
#   make-credentials.sh OUT_DIR [--domain N] [--days D] [--ca-name NAME] ROLE:ID...
# ROLE is robot, operator, float, dispatch or record. Writes OUT_DIR/ca.pem
# (+ ca.key, kept for adding identities later), OUT_DIR/<ID>.pem and <ID>.key
# per identity, and governance.p7s / permissions.p7s signed by the CA:
#  - no unauthenticated participant joins; discovery and liveliness are encrypted;
#  - teleop_command and assignment are encrypted, the other topics signed;
#  - only operator identities publish teleop commands, only dispatchers assignments.
# A process uses its identity with ARMADA_DDS_IDENTITY=OUT_DIR/<ID>.
# Run it again with more identities: the CA and existing identities are kept.
# --expired ID makes that identity's certificate already expired (tests).
set -euo pipefail

usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; }

[ $# -ge 1 ] || { usage >&2; exit 2; }
out="$1"; shift
domain=0
days=365
ca_name="armada fleet CA"
expired=""
identities=()
while [ $# -gt 0 ]; do
  case "$1" in
    --domain) domain="$2"; shift 2 ;;
    --days) days="$2"; shift 2 ;;
    --ca-name) ca_name="$2"; shift 2 ;;
    --expired) expired="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *:*) identities+=("$1"); shift ;;
    *) echo "make-credentials.sh: '$1' is not ROLE:ID or an option" >&2; exit 2 ;;
  esac
done

mkdir -p "$out/ca-db"
cd "$out"
touch ca-db/index.txt
[ -f ca-db/serial ] || echo 1000 > ca-db/serial
cat > ca-db/openssl.cnf <<EOF
[ ca ]
default_ca = armada
[ armada ]
dir = ca-db
database = ca-db/index.txt
serial = ca-db/serial
new_certs_dir = ca-db
certificate = ca.pem
private_key = ca.key
default_md = sha256
policy = anything
unique_subject = no
copy_extensions = none
[ anything ]
countryName = optional
organizationName = optional
commonName = supplied
EOF

if [ ! -f ca.pem ]; then
  openssl ecparam -name prime256v1 -genkey -noout -out ca.key 2>/dev/null
  openssl req -x509 -new -key ca.key -sha256 -days 3650 -subj "/C=XX/O=armada/CN=$ca_name" -out ca.pem
  echo "make-credentials.sh: created the CA $out/ca.pem"
fi

# The subject as Fast DDS compares it in permissions: RFC 2253 order.
subject_of() { echo "CN=$1,O=armada,C=XX"; }

for entry in "${identities[@]}"; do
  id="${entry#*:}"
  if [ -f "$id.pem" ] && [ "$id" != "$expired" ]; then continue; fi
  openssl ecparam -name prime256v1 -genkey -noout -out "$id.key" 2>/dev/null
  openssl req -new -key "$id.key" -subj "/C=XX/O=armada/CN=$id" -out "ca-db/$id.csr"
  if [ "$id" = "$expired" ]; then
    dates=(-startdate 20200101000000Z -enddate 20200102000000Z)
  else
    dates=(-days "$days")
  fi
  openssl ca -batch -config ca-db/openssl.cnf "${dates[@]}" -in "ca-db/$id.csr" -out "$id.pem" 2>/dev/null
  chmod 0640 "$id.key"
done

# Every identity ever made here, from the CA's database, with its role.
roles_file=ca-db/roles.txt
touch "$roles_file"
for entry in "${identities[@]}"; do
  grep -qx "$entry" "$roles_file" || echo "$entry" >> "$roles_file"
done

topics_of() {  # what ROLE may publish
  case "$1" in
    robot) echo "armada/observation armada/policy_embedding armada/rewind_reference armada/intervention_request armada/assignment_ack armada/robot_state armada/episode_event armada/service_status armada/sim_state" ;;
    operator) echo "armada/operator_status armada/assignment_ack armada/teleop_command armada/episode_event armada/service_status" ;;
    float) echo "armada/float_index armada/failure_alert armada/threshold_state armada/detector_status armada/service_status" ;;
    dispatch) echo "armada/assignment armada/dispatch_status armada/service_status" ;;
    record) echo "armada/service_status" ;;
    *) echo "make-credentials.sh: unknown role '$1' (robot, operator, float, dispatch, record)" >&2; exit 2 ;;
  esac
}

cat > governance.xml <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id>$domain</id></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
$(for t in teleop_command assignment; do cat <<EOT
        <topic_rule>
          <topic_expression>armada/$t</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
EOT
done)
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF

{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
  echo '  <permissions>'
  while read -r entry; do
    role="${entry%%:*}"; id="${entry#*:}"
    echo "    <grant name=\"$id\">"
    echo "      <subject_name>$(subject_of "$id")</subject_name>"
    echo "      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>"
    echo "      <allow_rule>"
    echo "        <domains><id>$domain</id></domains>"
    echo "        <publish><topics>"
    for t in $(topics_of "$role"); do echo "          <topic>$t</topic>"; done
    echo "        </topics></publish>"
    echo "        <subscribe><topics><topic>*</topic></topics></subscribe>"
    echo "      </allow_rule>"
    echo "      <default>DENY</default>"
    echo "    </grant>"
  done < "$roles_file"
  echo '  </permissions>'
  echo '</dds>'
} > permissions.xml

for doc in governance permissions; do
  openssl smime -sign -in "$doc.xml" -text -out "$doc.p7s" -signer ca.pem -inkey ca.key
done
echo "make-credentials.sh: $(wc -l < "$roles_file") identities in $out (governance.p7s, permissions.p7s signed by ca.pem)"
