ivorybill_add_tests(MODULE core
  SOURCES atomic_file_test.cpp contained_path_test.cpp hash_test.cpp image_test.cpp text_test.cpp
  LIBS ivorybill_core)
