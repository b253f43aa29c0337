#Head and body orientation(eqs.3 - 4, the paper's angle convention) and its smoothing over a
#track(docs / ORIENTATION.md).Depends on core only.
add_library(p2cws_orientation orientation.cpp track_orientation.cpp)
    target_link_libraries(p2cws_orientation PUBLIC p2cws_core opencv_core)
