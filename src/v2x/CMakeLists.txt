# ETSI V2X messages (CAM / DENM / CPM / MAPEM / SPATEM, UPER), GeoNetworking + BTP-B framing, pcap, UDP, and the
# DENM / CPM policies; see docs/V2X.md. Depends on core only.
add_library(p2cws_v2x
  cam.cpp
  cam_receiver.cpp
  cpm.cpp
  cpm_service.cpp
  denm.cpp
  denm_service.cpp
  geonet.cpp
  inputs.cpp
  its_container.cpp
  its_time.cpp
  mapem.cpp
  mapem_site.cpp
  pcap.cpp
  signal_phase.cpp
  signal_receiver.cpp
  transmitter.cpp
  udp.cpp
  uper.cpp
)
target_link_libraries(p2cws_v2x PUBLIC p2cws_core opencv_core)
add_subdirectory(security)
