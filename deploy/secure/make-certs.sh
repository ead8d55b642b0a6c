#!/bin/sh
# Make a private CA and a TLS certificate for one allocsvc service, with openssl.
#
#   deploy/secure/make-certs.sh OUTDIR [NAME ...]
#
# NAME: the DNS names and IP addresses clients use to reach the service (the certificate's
# subjectAltName; clients check it). Default: localhost 127.0.0.1.
# Writes into OUTDIR: ca.pem (give it to every client), ca.key (keep it offline: it signs),
# service.pem and service.key (the service's; mode 600). DAYS (env) sets the validity, 365.
set -eu

if [ $# -lt 1 ]; then
    echo "usage: $0 OUTDIR [NAME ...]" >&2
    exit 2
fi
out=$1
shift
[ $# -gt 0 ] || set -- localhost 127.0.0.1
days=${DAYS:-365}

san=""
for name in "$@"; do
    case $name in
        *[!0-9.]*) entry="DNS:$name" ;;  # not only digits and dots: a DNS name (IPv4 only)
        *) entry="IP:$name" ;;
    esac
    san="${san:+$san,}$entry"
done

mkdir -p "$out"
umask 077
openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days "$days" \
    -subj "/CN=allocsvc-ca" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
    -keyout "$out/ca.key" -out "$out/ca.pem" 2>/dev/null
openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
    -subj "/CN=$1" -keyout "$out/service.key" -out "$out/service.csr" 2>/dev/null
ext="$out/service.ext"
printf 'subjectAltName=%s\nbasicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth\n' \
    "$san" > "$ext"
openssl x509 -req -in "$out/service.csr" -CA "$out/ca.pem" -CAkey "$out/ca.key" \
    -CAcreateserial -days "$days" -extfile "$ext" -out "$out/service.pem" 2>/dev/null
rm -f "$out/service.csr" "$ext" "$out/ca.srl"
chmod 644 "$out/ca.pem" "$out/service.pem"
echo "$out: ca.pem ca.key service.pem service.key (subjectAltName $san, $days days)"
