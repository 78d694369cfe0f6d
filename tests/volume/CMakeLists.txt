ivorybill_add_tests(MODULE volume SOURCES hu_statistics_test.cpp LIBS ivorybill_volume)
