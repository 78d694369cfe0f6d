file(GLOB IVORYBILL_VOLUME_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(FILTER IVORYBILL_VOLUME_TESTS EXCLUDE REGEX "_slow_test\\.cpp$")
ivorybill_add_tests(MODULE volume SOURCES ${IVORYBILL_VOLUME_TESTS} LIBS ivorybill_volume ivorybill_io)
ivorybill_add_tests(MODULE volume NAME volume_slow SLOW SOURCES masks_large_slow_test.cpp LIBS ivorybill_volume)
ivorybill_add_tests(MODULE volume NAME volume_thin_slow SLOW SOURCES thin_structure_phantom_slow_test.cpp metal_phantom_slow_test.cpp
                    LIBS ivorybill_volume ivorybill_phantom)
# The solid bone mask as the bone_mask stage makes it (pipeline/stages/masks.h) on a phantom preset.
ivorybill_add_tests(MODULE volume NAME volume_solid_slow SLOW SOURCES bone_solid_phantom_slow_test.cpp
                    LIBS ivorybill_pipeline ivorybill_phantom)
