#!/bin/bash
# Makes an SROS2 keystore with openssl, in the layout `ros2 security create_keystore` and
# `ros2 security create_enclave` write: one CA (P-256) serving as identity and permissions CA,
# a governance document asking for authentication and encryption of everything, and one
# enclave per name given, each with its own key, certificate (CN = the enclave name) and
# permissions to publish and subscribe every topic on domains 0-230.
# usage: make_keystore.sh KEYSTORE ENCLAVE... (ENCLAVE like /kpe_encoder). Keys stay in KEYSTORE.
# KEY_FORMAT=sec1 writes the enclaves' keys as `openssl ec` does (SEC1 "EC PRIVATE KEY")
# instead of PKCS#8 ("PRIVATE KEY", what `openssl genpkey` and sros2 write).
set -eu
ks="$1"
shift
mkdir -p "$ks/public" "$ks/private" "$ks/enclaves"
ks="$(cd "$ks" && pwd)"
quiet() { "$@" >/dev/null 2>&1 || { echo "make_keystore: failed: $*" >&2; exit 1; }; }

# The CA, self-signed, ten years; identity and permissions CA are the same (symlinks, as sros2).
quiet openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$ks/private/ca.key.pem"
quiet openssl req -new -x509 -sha256 -days 3650 -key "$ks/private/ca.key.pem" \
  -subj "/CN=kpe_test_ca_$$" -addext basicConstraints=critical,CA:TRUE -out "$ks/public/ca.cert.pem"
for role in identity_ca permissions_ca; do
  ln -sfn ca.cert.pem "$ks/public/$role.cert.pem"
  ln -sfn ca.key.pem "$ks/private/$role.key.pem"
done
sign() { quiet openssl smime -sign -text -in "$1" -out "$2" -signer "$ks/public/ca.cert.pem" -inkey "$ks/private/ca.key.pem"; }

cat >"$ks/enclaves/governance.xml" <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>0</min>
          <max>230</max>
        </id_range>
      </domains>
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
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$ks/enclaves/governance.xml" "$ks/enclaves/governance.p7s"

for name in "$@"; do
  dir="$ks/enclaves/${name#/}"
  mkdir -p "$dir"
  up="$(realpath --relative-to="$dir" "$ks")"
  ln -sfn "$up/public/identity_ca.cert.pem" "$dir/identity_ca.cert.pem"
  ln -sfn "$up/public/permissions_ca.cert.pem" "$dir/permissions_ca.cert.pem"
  ln -sfn "$up/enclaves/governance.p7s" "$dir/governance.p7s"
  quiet openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$dir/key.pem"
  if [ "${KEY_FORMAT:-pkcs8}" = sec1 ]; then
    quiet openssl ec -in "$dir/key.pem" -out "$dir/key.pem"
    grep -q "BEGIN EC PRIVATE KEY" "$dir/key.pem" || { echo "make_keystore: no SEC1 key" >&2; exit 1; }
    echo "make_keystore: $name key in SEC1 (EC PRIVATE KEY)" >&2
  fi
  # The CN is the enclave name; its slashes are escaped for -subj.
  quiet openssl req -new -sha256 -key "$dir/key.pem" -subj "/CN=${name//\//\\/}" -out "$dir/req.csr"
  quiet openssl x509 -req -sha256 -days 3650 -in "$dir/req.csr" -CA "$ks/public/ca.cert.pem" \
    -CAkey "$ks/private/ca.key.pem" -set_serial "0x$(openssl rand -hex 8)" -out "$dir/cert.pem"
  rm -f "$dir/req.csr"
  cat >"$dir/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name</subject_name>
      <validity>
        <not_before>2020-01-01T00:00:00</not_before>
        <not_after>2036-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>230</max>
          </id_range>
        </domains>
        <publish>
          <topics>
            <topic>*</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>*</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$dir/permissions.xml" "$dir/permissions.p7s"
done
