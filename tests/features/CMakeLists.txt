# Table II (src/features): the PCNC CSV format, and both extractors (pcnc and metric modes) on
# hand-computed values: no models, fast.
p2cws_add_test(test_features SOURCES test_pcnc_csv.cpp test_pcnc_features.cpp
  test_metric_features.cpp LIBS p2cws_features p2cws_site)
