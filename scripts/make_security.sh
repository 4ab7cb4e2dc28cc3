#!/usr/bin/env bash
# Makes the DDS Security files of a bftsmpc deployment in DIR (openssl only):
#   ca_cert.pem, ca_key.pem       a self-signed CA (ECDSA P-256): the identity CA and the
#                                 permissions CA of every participant
#   NAME_cert.pem, NAME_key.pem   one identity per participant, subject /C=DE/O=bftsmpc/CN=NAME,
#                                 for NAME in scenario fusion belief planner monitor
#   governance.smime              deploy/security/governance.xml signed by the CA: no
#                                 unauthenticated participant, encrypted RTPS, discovery,
#                                 liveliness, metadata and data, read and write access control
#   permissions.smime             deploy/security/permissions.xml signed by the CA: what each
#                                 identity may publish and subscribe to (docs/security.md)
# Usage: scripts/make_security.sh DIR [CA_NAME]
#   DIR is created (mode 700) if missing; files already in it are replaced. CA_NAME is the CA's
#   common name (default "bftsmpc CA"); a second DIR with another CA_NAME is a foreign CA.
# The private keys (*_key.pem) are secrets: never commit them (.gitignore has *_key.pem).
set -euo pipefail
if [ $# -lt 1 ] || [ $# -gt 2 ] || [ -z "$1" ]; then
  echo "usage: make_security.sh DIR [CA_NAME]" >&2
  exit 2
fi
command -v openssl >/dev/null || { echo "make_security: openssl not found (Debian package openssl)" >&2; exit 1; }
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/../deploy/security" && pwd)"
DIR="$1"
CA_NAME="${2:-bftsmpc CA}"
IDENTITIES=(scenario fusion belief planner monitor)
DAYS=3650
umask 077
mkdir -p "$DIR"
cd "$DIR"
openssl ecparam -name prime256v1 -genkey -noout -out ca_key.pem
openssl req -x509 -new -key ca_key.pem -sha256 -days $DAYS -subj "/C=DE/O=bftsmpc/CN=$CA_NAME" -out ca_cert.pem
for n in "${IDENTITIES[@]}"; do
  openssl ecparam -name prime256v1 -genkey -noout -out "${n}_key.pem"
  openssl req -new -key "${n}_key.pem" -subj "/C=DE/O=bftsmpc/CN=$n" -out "$n.csr"
  openssl x509 -req -in "$n.csr" -CA ca_cert.pem -CAkey ca_key.pem -CAcreateserial -sha256 -days $DAYS \
    -out "${n}_cert.pem" 2>/dev/null
  rm -f "$n.csr"
done
rm -f ca_cert.srl
cp "$SRC/governance.xml" "$SRC/permissions.xml" .
openssl smime -sign -in governance.xml -text -out governance.smime -signer ca_cert.pem -inkey ca_key.pem
openssl smime -sign -in permissions.xml -text -out permissions.smime -signer ca_cert.pem -inkey ca_key.pem
openssl smime -verify -in governance.smime -CAfile ca_cert.pem -out /dev/null 2>/dev/null
openssl smime -verify -in permissions.smime -CAfile ca_cert.pem -out /dev/null 2>/dev/null
chmod 644 ./*.pem ./*.smime ./*.xml
chmod 600 ./*_key.pem
echo "make_security: CA '$CA_NAME' and identities ${IDENTITIES[*]} in $(pwd)"
