# Site model (docs/SITE.md): crosswalks, regions, roads, lanes, ground-plane homography.
add_library(p2cws_site site.cpp)
target_link_libraries(p2cws_site PUBLIC p2cws_core opencv_core PRIVATE opencv_imgproc opencv_calib3d yaml-cpp)
