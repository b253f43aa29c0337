p2cws_add_test(test_site SOURCES test_site.cpp LIBS p2cws_site)
# Multi-camera sites: views, footprints, overlaps against the full view of sites/vtest.yaml.
p2cws_add_test(test_site_cameras SOURCES test_cameras.cpp LIBS p2cws_site p2cws_pipeline
  opencv_imgproc)
