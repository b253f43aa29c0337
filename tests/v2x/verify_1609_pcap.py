#!/usr/bin/env python3
"""Independent check of the IEEE 1609.2 signatures in a pcap (tests/v2x/test_security_interop).

Nothing here is P2CWS code: Wireshark's dissector (tshark -T json -x) finds each signedData's
ToBeSignedData octets, its signer and its signature; python3-cryptography (Debian) verifies the
ECDSA P-256 signature over SHA-256(tbs) || SHA-256(at.cert) (IEEE 1609.2 5.3.1) with the public
key of at.cert. The key is read from the certificate's fixed COER tail: an explicit
EtsiTs103097Certificate ends with verifyKeyIndicator ... compressed-y-0/1 (tag 0x82/0x83, 32
octets of x) followed by the signature (0x80 0x80, 32 octets r, 32 octets s).

Usage: verify_1609_pcap.py PCAP AT_CERT
Prints one line per packet ("ok N signer" / "BAD N why") and a summary line
"verified V of T, digest D, certificate C"; exit 0 when every secured packet verifies, 1 otherwise.
"""
import hashlib
import json
import subprocess
import sys

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import hashes
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.hazmat.primitives.asymmetric.utils import encode_dss_signature


def pairs(items):
    d = {}
    for k, v in items:
        d.setdefault(k, []).append(v)
    return d


def find(node, key):
    """Every value of `key` anywhere below `node` (document order)."""
    out = []
    if isinstance(node, dict):
        for k, vs in node.items():
            for v in vs:
                if k == key:
                    out.append(v)
                out.extend(find(v, key))
    elif isinstance(node, list):
        for v in node:
            out.extend(find(v, key))
    return out


def raw_bytes(raw):
    # tshark -x: [hex, offset, length, bitmask, type]
    return bytes.fromhex(raw[0] if isinstance(raw, list) else raw)


def main():
    pcap, cert_path = sys.argv[1], sys.argv[2]
    cert = open(cert_path, "rb").read()
    tail = cert[-66 - 33:]
    if tail[0] not in (0x82, 0x83) or cert[-66:-64] != b"\x80\x80":
        print("at.cert does not end with a compressed P-256 key and a P-256 signature")
        return 2
    point = bytes([tail[0] - 0x80]) + tail[1:33]
    key = ec.EllipticCurvePublicKey.from_encoded_point(ec.SECP256R1(), point)
    cert_hash = hashlib.sha256(cert).digest()
    hashed_id8 = cert_hash[-8:].hex()

    out = subprocess.run(["tshark", "-r", pcap, "-T", "json", "-x"], check=True,
                         capture_output=True, text=True).stdout
    packets = json.loads(out, object_pairs_hook=pairs)
    total = verified = digest = certificate = 0
    for n, pkt in enumerate(packets, 1):
        signed = find(pkt, "ieee1609dot2.signedData_element")
        if not signed:
            print(f"BAD {n} not signed")
            total += 1
            continue
        sd = signed[0]  # the outer signedData (certificates inside carry no signedData)
        total += 1
        tbs = raw_bytes(sd["ieee1609dot2.tbsData_element_raw"][0])
        sig_tree = sd["ieee1609dot2.signature_tree"][0]
        r = raw_bytes(find(sig_tree, "ieee1609dot2.x_only_raw")[0])
        s = raw_bytes(find(sig_tree, "ieee1609dot2.sSig_raw")[0])
        signer = sd["ieee1609dot2.signer_tree"][0]
        digests = find(signer, "ieee1609dot2.digest")
        if digests:
            kind = "digest"
            if digests[0].replace(":", "") != hashed_id8:
                print(f"BAD {n} digest {digests[0]} is not at.cert's HashedId8 {hashed_id8}")
                continue
            digest += 1
        else:
            kind = "certificate"
            certificate += 1
        msg = hashlib.sha256(tbs).digest() + cert_hash
        der = encode_dss_signature(int.from_bytes(r, "big"), int.from_bytes(s, "big"))
        try:
            key.verify(der, msg, ec.ECDSA(hashes.SHA256()))
        except InvalidSignature:
            print(f"BAD {n} signature")
            continue
        verified += 1
        print(f"ok {n} {kind}")
    print(f"verified {verified} of {total}, digest {digest}, certificate {certificate}")
    return 0 if total > 0 and verified == total else 1


if __name__ == "__main__":
    sys.exit(main())
