p2cws_add_test(test_io SOURCES test_vehicle_report.cpp test_annotated_video.cpp LIBS p2cws_io)
# Face privacy (a Haar face detector before and after, opencv_objdetect) and the clip writer.
p2cws_add_test(test_clips_io SOURCES test_privacy.cpp test_clip_writer.cpp
  LIBS p2cws_io opencv_objdetect opencv_imgcodecs)
# Against a local RTSP server (tools/rtsp_test_server.py) and the demo video.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MOSQUITTO_IO_TEST REQUIRED IMPORTED_TARGET libmosquitto)
p2cws_add_test(test_live_source SOURCES test_live_source.cpp LIBS p2cws_io PkgConfig::MOSQUITTO_IO_TEST)
