#!/usr/bin/env bash
# Certificates for the Zenoh fleet: one CA, and a certificate per identity that the routers'
# access control names (deploy/zenoh/router.json5).
#
#   deploy/zenoh/gen-certs.sh OUT_DIR ROUTER_NAME [ROUTER_NAME...]
#
# makes OUT_DIR/ca.pem (+ ca.key: keep it offline), router.pem/.key (serverAuth+clientAuth,
# every ROUTER_NAME as a subject alternative name: the names trainers and the teacher dial,
# e.g. zenoh-router-1.example.org, zenoh-router, localhost), teacher.pem/.key (CN
# safestep-teacher) and trainer.pem/.key (CN safestep-trainer; one shared trainer identity,
# since every trainer has the same rights). EC P-256 keys, 825 days. Rotate by re-running
# with the same CA key: ca.key is reused when present.
set -euo pipefail
out=${1:?usage: gen-certs.sh OUT_DIR ROUTER_NAME [ROUTER_NAME...]}
shift
[ $# -ge 1 ] || { echo "gen-certs.sh: name at least one router" >&2; exit 2; }
mkdir -p "$out"
cd "$out"
days=825

if [ ! -f ca.key ]; then
  openssl ecparam -name prime256v1 -genkey -noout -out ca.key
  openssl req -x509 -new -key ca.key -sha256 -days 3650 -subj "/CN=safestep-fleet-ca" \
    -addext "basicConstraints=critical,CA:true" -addext "keyUsage=critical,keyCertSign,cRLSign" \
    -out ca.pem
fi

issue() {  # issue NAME CN EXTENDED_KEY_USAGE [SAN]
  local name=$1 cn=$2 eku=$3 san=${4:-}
  openssl ecparam -name prime256v1 -genkey -noout -out "$name.key"
  openssl req -new -key "$name.key" -subj "/CN=$cn" -out "$name.csr"
  {
    echo "basicConstraints=critical,CA:false"
    echo "keyUsage=critical,digitalSignature"
    echo "extendedKeyUsage=$eku"
    [ -n "$san" ] && echo "subjectAltName=$san"
  } >"$name.ext"
  openssl x509 -req -in "$name.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -sha256 \
    -days "$days" -extfile "$name.ext" -out "$name.pem" 2>/dev/null
  rm -f "$name.csr" "$name.ext"
  chmod 0600 "$name.key"
}

sans=()
for router in "$@"; do
  if [[ $router =~ ^[0-9.]+$ || $router == *:* ]]; then sans+=("IP:$router"); else sans+=("DNS:$router"); fi
done
issue router safestep-router serverAuth,clientAuth "$(IFS=,; echo "${sans[*]}")"
issue teacher safestep-teacher clientAuth
issue trainer safestep-trainer clientAuth
chmod 0600 ca.key
echo "certificates in $out: ca.pem router.pem teacher.pem trainer.pem (+ .key)"
