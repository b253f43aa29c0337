# F_t of Table II in one place (docs/FEATURES.md): the value layout, the model-input encoding,
# the PCNC CSV format, the pose columns, and the two extractors — `pcnc` (the reference's pixel
# arithmetic) and `metric` (eqs. 5-9 in metres; eq. 5 in knowledge_base.h).
add_library(p2cws_features
  pcnc_csv.cpp
  feature_vector.cpp
  feature_csv.cpp
  pose_features.cpp
  knowledge_base.cpp
  pcnc_features.cpp
  metric_features.cpp
)
target_link_libraries(p2cws_features PUBLIC p2cws_core p2cws_site p2cws_orientation opencv_core)
