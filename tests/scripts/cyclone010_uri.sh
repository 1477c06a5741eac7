# Sourced by the secured Cyclone 0.10 scripts: `cyclone010_uri KEYSTORE ENCLAVE` prints Cyclone
# DDS 0.10's configuration for that SROS2 enclave, with Debian's security plugins
# (libddsc0debian): authentication, access control and cryptography from the keystore.
plugins="$(dirname "$(realpath "$(ls /usr/lib/*/libddsc.so | head -1)")")/libddsc0debian"
cyclone010_uri() {
  local e="$1/enclaves/$2" l="$plugins"
  echo "<CycloneDDS><Domain id=\"any\"><Security>\
<Authentication><Library path=\"$l/libdds_security_auth.so\" initFunction=\"init_authentication\" finalizeFunction=\"finalize_authentication\"/>\
<IdentityCertificate>file:$e/cert.pem</IdentityCertificate><PrivateKey>file:$e/key.pem</PrivateKey><IdentityCA>file:$e/identity_ca.cert.pem</IdentityCA></Authentication>\
<AccessControl><Library path=\"$l/libdds_security_ac.so\" initFunction=\"init_access_control\" finalizeFunction=\"finalize_access_control\"/>\
<PermissionsCA>file:$e/permissions_ca.cert.pem</PermissionsCA><Governance>file:$e/governance.p7s</Governance><Permissions>file:$e/permissions.p7s</Permissions></AccessControl>\
<Cryptographic><Library path=\"$l/libdds_security_crypto.so\" initFunction=\"init_crypto\" finalizeFunction=\"finalize_crypto\"/></Cryptographic>\
</Security></Domain></CycloneDDS>"
}
