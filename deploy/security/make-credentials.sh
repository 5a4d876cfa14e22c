#!/usr/bin/env bash
# DDS Security credentials for an armada fleet, with plain openssl:
#   make-credentials.sh OUT_DIR [--domain N] [--days D] [--ca-name NAME]
#                       [--ca-dir DIR] [--owner USER[:GROUP]] [--revoke ID]... ROLE:ID...
# ROLE is robot, operator, float, dispatch or record; ID is letters, digits,
# '_', '-' or '.'. OUT_DIR is the folder every host gets a copy of: ca.pem,
# crl.pem (revoked identities), governance.p7s, permissions.p7s, and each
# identity's <ID>.pem and <ID>.key (a host keeps only its own keys).
# The CA's private key and database live apart, in --ca-dir (default:
# OUT_DIR's sibling "<OUT_DIR>-ca"), never copied to a host.
#  - no unauthenticated participant joins; discovery and liveliness are encrypted;
#  - topics with images, commands, requests, assignments or verdicts are
#    encrypted, the others signed;
#  - an identity publishes only its role's topics, in its own partition:
#    robot/<ID>, operator/<ID>, float, dispatch or record.
# A process uses its identity with ARMADA_DDS_IDENTITY=OUT_DIR/<ID>.
# Run it again with more identities: the CA and existing identities are kept.
# --owner: the keys belong to USER (group GROUP, default USER's) and are 0640;
#   as root the default is root:armada when the armada user exists.
# --revoke ID: revokes ID's certificate (crl.pem) and reissues the
#   permissions without it; copy crl.pem and permissions.p7s to every host.
# --expired ID makes that identity's certificate already expired (tests).
set -euo pipefail

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
fail() { echo "make-credentials.sh: $*" >&2; exit 2; }

[ $# -ge 1 ] || { usage >&2; exit 2; }
case "$1" in -h|--help) usage; exit 0 ;; -*) fail "the first argument is OUT_DIR, not '$1'" ;; esac
out="$1"; shift
domain=0
days=365
ca_name="armada fleet CA"
ca_dir=""
owner=""
expired=""
identities=()
revoked=()
valid_id='^[A-Za-z0-9_.-]+$'
while [ $# -gt 0 ]; do
  case "$1" in
    --domain|--days|--ca-name|--ca-dir|--owner|--expired|--revoke)
      [ $# -ge 2 ] || fail "$1 needs a value" ;;&
    --domain) [[ "$2" =~ ^[0-9]+$ ]] && [ "$2" -le 232 ] || fail "--domain: '$2' is not a domain id (0-232)"
      domain="$2"; shift 2 ;;
    --days) [[ "$2" =~ ^[1-9][0-9]*$ ]] || fail "--days: '$2' is not a number of days"; days="$2"; shift 2 ;;
    --ca-name) ca_name="$2"; shift 2 ;;
    --ca-dir) ca_dir="$2"; shift 2 ;;
    --owner) owner="$2"; shift 2 ;;
    --expired) expired="$2"; shift 2 ;;
    --revoke) [[ "$2" =~ $valid_id ]] || fail "--revoke: '$2' is not an identity id"; revoked+=("$2"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *:*)
      role="${1%%:*}"; id="${1#*:}"
      case "$role" in robot|operator|float|dispatch|record) ;;
        *) fail "'$1': unknown role '$role' (robot, operator, float, dispatch, record)" ;; esac
      [[ "$id" =~ $valid_id ]] || fail "'$1': the id may hold letters, digits, '_', '-' and '.' only"
      identities+=("$1"); shift ;;
    *) fail "'$1' is not ROLE:ID or an option" ;;
  esac
done

if [ -n "$owner" ]; then
  key_user="${owner%%:*}"
  key_group="${owner#*:}"; [ "$key_group" != "$owner" ] || key_group="$(id -gn "$key_user" 2>/dev/null || true)"
  id "$key_user" >/dev/null 2>&1 || fail "--owner: no user '$key_user'"
  getent group "$key_group" >/dev/null || fail "--owner: no group '$key_group'"
elif [ "$(id -u)" = 0 ] && id armada >/dev/null 2>&1; then
  key_user=root; key_group=armada
else
  key_user=""; key_group=""
fi

# One ROLE per ID, also within this run.
declare -A role_of=()
for entry in "${identities[@]}"; do
  id="${entry#*:}"
  [ -z "${role_of[$id]:-}" ] || [ "${role_of[$id]}" = "${entry%%:*}" ] || fail "'$entry': $id is also ${role_of[$id]}:$id"
  role_of[$id]="${entry%%:*}"
done

mkdir -p "$out"
out="$(cd "$out" && pwd -P)"
[ -n "$ca_dir" ] || ca_dir="$out-ca"
case "$(realpath -m -- "$ca_dir")/" in
  "$out"/*) fail "--ca-dir must not be inside OUT_DIR: OUT_DIR is copied to every host" ;;
esac
if [ ! -d "$ca_dir" ]; then
  mkdir -p "$ca_dir"
  chmod 0700 "$ca_dir"
fi
ca_dir="$(cd "$ca_dir" && pwd -P)"
# An older layout kept the CA key inside OUT_DIR: move it out.
for old in ca.key ca-db; do
  if [ -e "$out/$old" ]; then
    [ ! -e "$ca_dir/$old" ] || fail "$out/$old and $ca_dir/$old both exist; keep one"
    mv "$out/$old" "$ca_dir/$old"
    echo "make-credentials.sh: moved $out/$old to $ca_dir (the CA's key stays off the hosts)"
  fi
done

db="$ca_dir/ca-db"
mkdir -p "$db"
touch "$db/index.txt"
[ -f "$db/serial" ] || echo 1000 > "$db/serial"
[ -f "$db/crlnumber" ] || echo 1000 > "$db/crlnumber"
cat > "$db/openssl.cnf" <<EOF
[ ca ]
default_ca = armada
[ armada ]
dir = $db
database = $db/index.txt
serial = $db/serial
crlnumber = $db/crlnumber
new_certs_dir = $db
certificate = $out/ca.pem
private_key = $ca_dir/ca.key
default_md = sha256
default_crl_days = 3650
policy = anything
unique_subject = no
copy_extensions = none
[ anything ]
countryName = optional
organizationName = optional
commonName = supplied
EOF

if [ ! -f "$out/ca.pem" ]; then
  [ ! -f "$ca_dir/ca.key" ] || fail "$ca_dir/ca.key exists without $out/ca.pem; restore ca.pem"
  (umask 077; openssl ecparam -name prime256v1 -genkey -noout -out "$ca_dir/ca.key" 2>/dev/null)
  openssl req -x509 -new -key "$ca_dir/ca.key" -sha256 -days 3650 -subj "/C=XX/O=armada/CN=$ca_name" \
    -out "$out/ca.pem"
  echo "make-credentials.sh: created the CA $out/ca.pem (its key: $ca_dir/ca.key)"
fi
[ -f "$ca_dir/ca.key" ] || fail "$ca_dir/ca.key is missing: the CA's key is needed to sign (--ca-dir)"

roles_file="$db/roles.txt"
touch "$roles_file"
role_in_file() { grep -E "^[a-z]+:" "$roles_file" | grep -F -x -e "robot:$1" -e "operator:$1" -e "float:$1" \
  -e "dispatch:$1" -e "record:$1" || true; }
for entry in "${identities[@]}"; do
  id="${entry#*:}"
  known="$(role_in_file "$id")"
  [ -z "$known" ] || [ "$known" = "$entry" ] || fail "'$entry': $id is already $known"
done
for entry in "${identities[@]}"; do
  grep -qxF "$entry" "$roles_file" || echo "$entry" >> "$roles_file"
done

for entry in "${identities[@]}"; do
  id="${entry#*:}"
  if [ -f "$out/$id.pem" ] && [ "$id" != "$expired" ]; then continue; fi
  (umask 077; openssl ecparam -name prime256v1 -genkey -noout -out "$out/$id.key" 2>/dev/null)
  openssl req -new -key "$out/$id.key" -subj "/C=XX/O=armada/CN=$id" -out "$db/$id.csr"
  if [ "$id" = "$expired" ]; then
    dates=(-startdate 20200101000000Z -enddate 20200102000000Z)
  else
    dates=(-days "$days")
  fi
  openssl ca -batch -config "$db/openssl.cnf" "${dates[@]}" -in "$db/$id.csr" -out "$out/$id.pem" 2>/dev/null
  chmod 0640 "$out/$id.key"
  if [ -n "$key_user" ]; then chown "$key_user:$key_group" "$out/$id.key"; fi
done

for id in "${revoked[@]}"; do
  known="$(role_in_file "$id")"
  [ -n "$known" ] || fail "--revoke $id: no such identity in $roles_file"
  # Every certificate still valid for this id, not only the newest.
  serials="$(awk -F'\t' -v cn="/CN=$id" '$1 == "V" && substr($6, length($6) - length(cn) + 1) == cn { print $4 }' \
    "$db/index.txt")"
  [ -n "$serials" ] || fail "--revoke $id: no valid certificate of it in $db/index.txt"
  for serial in $serials; do
    openssl ca -config "$db/openssl.cnf" -revoke "$db/$serial.pem" 2>/dev/null \
      || fail "--revoke $id: openssl could not revoke $db/$serial.pem"
  done
  grep -vxF "$known" "$roles_file" > "$roles_file.new" || true
  mv "$roles_file.new" "$roles_file"
  rm -f "$out/$id.pem" "$out/$id.key"
  echo "make-credentials.sh: revoked $id; copy crl.pem and permissions.p7s to every host"
done
openssl ca -config "$db/openssl.cnf" -gencrl -out "$out/crl.pem" 2>/dev/null

topics_of() {  # what ROLE may publish
  case "$1" in
    robot) echo "observation policy_embedding rewind_reference intervention_request assignment_ack robot_state episode_event service_status sim_state policy_action arm_state camera_frames arm_command" ;;
    operator) echo "operator_status assignment_ack teleop_command episode_event failure_alert service_status" ;;
    float) echo "float_index failure_alert threshold_state detector_status service_status" ;;
    dispatch) echo "assignment dispatch_status service_status" ;;
    record) echo "service_status" ;;
  esac
}
partition_of() {  # where ROLE:ID publishes (src/dds sources.hpp)
  case "$1" in
    robot|operator) echo "$1/$2" ;;
    *) echo "$1" ;;
  esac
}

# Images, commands, requests, assignments and verdicts: nobody reads them off the wire.
encrypted="observation camera_frames teleop_command arm_command policy_action intervention_request assignment assignment_ack episode_event"
cat > "$out/governance.xml" <<EOF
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
$(for t in $encrypted; do cat <<EOT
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
    [ -n "$entry" ] || continue
    role="${entry%%:*}"; id="${entry#*:}"
    echo "    <grant name=\"$id\">"
    echo "      <subject_name>CN=$id,O=armada,C=XX</subject_name>"
    echo "      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>"
    echo "      <allow_rule>"
    echo "        <domains><id>$domain</id></domains>"
    echo "        <publish><topics>"
    for t in $(topics_of "$role"); do echo "          <topic>armada/$t</topic>"; done
    echo "        </topics><partitions><partition>$(partition_of "$role" "$id")</partition></partitions></publish>"
    echo "        <subscribe><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></subscribe>"
    echo "      </allow_rule>"
    echo "      <default>DENY</default>"
    echo "    </grant>"
  done < "$roles_file"
  echo '  </permissions>'
  echo '</dds>'
} > "$out/permissions.xml"

for doc in governance permissions; do
  openssl smime -sign -in "$out/$doc.xml" -text -out "$out/$doc.p7s" -signer "$out/ca.pem" -inkey "$ca_dir/ca.key"
done
echo "make-credentials.sh: $(grep -c . "$roles_file" || true) identities in $out (governance.p7s, permissions.p7s, crl.pem signed by ca.pem; the CA's key in $ca_dir)"
