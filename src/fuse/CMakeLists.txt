# Cross-camera association on the ground plane (docs/SITE.md, "Several cameras").
add_library(p2cws_fuse associator.cpp)
target_link_libraries(p2cws_fuse PUBLIC p2cws_core p2cws_site opencv_core)
