p2cws_add_test(test_site SOURCES test_site.cpp LIBS p2cws_site)
