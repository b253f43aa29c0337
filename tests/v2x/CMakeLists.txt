# V2X stage tests (docs/V2X.md). test_v2x_tshark needs the Debian package tshark (skips without
# it unless P2CWS_REQUIRE_DATA=1).
p2cws_add_test(test_v2x
  SOURCES test_uper.cpp test_its_time.cpp test_known_answer.cpp test_roundtrip.cpp
          test_geonet.cpp test_cam_receiver.cpp test_services.cpp test_transport.cpp
  LIBS p2cws_v2x)
p2cws_add_test(test_v2x_tshark
  SOURCES test_tshark.cpp
  LIBS p2cws_v2x)

# Fuzz entry points (tests/v2x/fuzz, docs/V2X.md): the committed corpus and every regression
# input are replayed in the normal build; tools/fuzz.sh runs the libFuzzer targets.
p2cws_add_test(test_v2x_fuzz_corpus
  SOURCES test_fuzz_corpus.cpp fuzz/fuzz_entries.cpp
  LIBS p2cws_v2x)
add_executable(v2x_make_fuzz_corpus EXCLUDE_FROM_ALL fuzz/make_corpus.cpp)
target_include_directories(v2x_make_fuzz_corpus PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(v2x_make_fuzz_corpus PRIVATE p2cws_v2x)

# Bounded libFuzzer run (3 s per target, after a one-off sanitizer build of ~2 min on 2 cores)
# when clang-14 is installed; P2CWS_FUZZ_SMOKE=OFF leaves it out. Longer runs: tools/fuzz.sh.
find_program(P2CWS_FUZZ_CXX clang++-14)
option(P2CWS_FUZZ_SMOKE "Register the bounded V2X fuzz run as a CTest test" ON)
if(P2CWS_FUZZ_CXX AND P2CWS_FUZZ_SMOKE)
  add_test(NAME v2x_fuzz_smoke
    COMMAND bash ${CMAKE_SOURCE_DIR}/tools/fuzz.sh --seconds 3 --jobs 2
            --build-dir ${CMAKE_BINARY_DIR}/fuzz)
  set_tests_properties(v2x_fuzz_smoke PROPERTIES LABELS fuzz TIMEOUT 900)
endif()

# IEEE 1609.2 / TS 103 097 security (docs/V2X.md, "Security"): COER known answers, ECDSA, the
# test PKI, start-up errors and the verifier; the interop test needs tshark and
# python3-cryptography (skips without them unless P2CWS_REQUIRE_DATA=1).
p2cws_add_test(test_v2x_security
  SOURCES test_security.cpp
  LIBS p2cws_v2x_security)
p2cws_add_test(test_v2x_security_interop
  SOURCES test_security_interop.cpp
  LIBS p2cws_v2x_security nlohmann_json::nlohmann_json)
add_dependencies(test_v2x_security_interop p2cws)
# Security fuzz entry points (certificate, secured_data): corpus + regressions replayed here;
# tools/fuzz.sh runs the libFuzzer targets. v2x_make_security_corpus writes the seeds.
p2cws_add_test(test_v2x_fuzz_security_corpus
  SOURCES test_fuzz_security_corpus.cpp fuzz/fuzz_security_entries.cpp
  LIBS p2cws_v2x_security)
add_executable(v2x_make_security_corpus EXCLUDE_FROM_ALL fuzz/make_security_corpus.cpp)
target_link_libraries(v2x_make_security_corpus PRIVATE p2cws_v2x_security)
# MAPEM / SPATEM (docs/V2X.md): codec, phase prediction, receiver, `site from-mapem` (yaml-cpp
# reads the written site back); the tshark interop test skips without tshark like test_v2x_tshark.
p2cws_add_test(test_v2x_mapem
  SOURCES test_mapem.cpp
  LIBS p2cws_v2x p2cws_site yaml-cpp)
add_dependencies(test_v2x_mapem p2cws)  # `p2cws site from-mapem` end to end
p2cws_add_test(test_v2x_mapem_tshark
  SOURCES test_mapem_tshark.cpp
  LIBS p2cws_v2x)
