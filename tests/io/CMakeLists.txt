p2cws_add_test(test_io SOURCES test_vehicle_report.cpp LIBS p2cws_io)
