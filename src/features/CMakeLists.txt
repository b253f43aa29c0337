# Feature stage: PCNC CSV format and the F_t vector of Table II (no LibTorch).
add_library(p2cws_features
  pcnc_csv.cpp
  feature_vector.cpp
  feature_csv.cpp
)
target_link_libraries(p2cws_features PUBLIC p2cws_core)
