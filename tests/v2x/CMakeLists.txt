# V2X stage tests (docs/V2X.md). test_v2x_tshark needs the Debian package tshark (skips without
# it unless P2CWS_REQUIRE_DATA=1).
p2cws_add_test(test_v2x
  SOURCES test_uper.cpp test_its_time.cpp test_known_answer.cpp test_roundtrip.cpp
          test_geonet.cpp test_cam_receiver.cpp test_services.cpp
  LIBS p2cws_v2x)
p2cws_add_test(test_v2x_tshark
  SOURCES test_tshark.cpp
  LIBS p2cws_v2x)
