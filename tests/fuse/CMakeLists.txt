# Cross-camera association on the ground plane (src/fuse).
p2cws_add_test(test_fuse SOURCES test_associator.cpp LIBS p2cws_fuse p2cws_site)
# Two overlapping crops of the demo video as two cameras, associated, against the full view.
p2cws_add_test(test_fuse_two_crops SOURCES test_two_crops.cpp LIBS p2cws_fuse p2cws_site
  p2cws_pipeline)
