p2cws_add_test(test_core SOURCES test_types.cpp test_geometry.cpp LIBS p2cws_core)
