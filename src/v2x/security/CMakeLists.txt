# IEEE 1609.2 / ETSI TS 103 097 security for the V2X messages (docs/V2X.md, "Security"): our
# COER codec, the certificate and signed-data structures, ECDSA P-256 with OpenSSL's libcrypto,
# the test PKI, credentials and trust store, the signer and the verifier of received packets.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(p2cws_v2x_security
  coer.cpp
  crypto.cpp
  ieee1609.cpp
  pki.cpp
  secured.cpp
)
target_link_libraries(p2cws_v2x_security PUBLIC p2cws_v2x PRIVATE OpenSSL::Crypto)
# OPENSSL_free and friends pass __FILE__ to libcrypto: without this the installed binary would
# carry the build tree's path (scripts/package.sh refuses such a binary).
target_compile_definitions(p2cws_v2x_security PRIVATE OPENSSL_NO_FILENAMES)
