# Cross-camera association on the ground plane (src/fuse).
p2cws_add_test(test_fuse SOURCES test_associator.cpp LIBS p2cws_fuse p2cws_site)
