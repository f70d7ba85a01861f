argonaut_test(phonemes_unit_test SOURCES alphabet_test.cpp profile_test.cpp coding_test.cpp
              LIBS argonaut::phonemes)
target_include_directories(phonemes_unit_test PRIVATE ${PROJECT_SOURCE_DIR}/phonemes/src)
find_library(FEC_LIBRARY NAMES fec REQUIRED)
target_link_libraries(phonemes_unit_test PRIVATE ${FEC_LIBRARY})
argonaut_test(phonemes_roundtrip_test SOURCES roundtrip_test.cpp LIBS argonaut::phonemes)
argonaut_test(phonemes_channel_test SOURCES channel_test.cpp LIBS argonaut::phonemes LABELS integration)
argonaut_test(phonemes_robustness_test SOURCES robustness_test.cpp nomalloc_test.cpp LIBS argonaut::phonemes)
# nomalloc_test.cpp replaces the global operator new/delete with malloc/free; with the sanitizer
# flags GCC inlines gtest's `new TestClass` ... `delete` and then flags the (matching) free as
# -Wmismatched-new-delete, which -Werror turns into a build failure of the asan preset.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(nomalloc_test.cpp PROPERTIES COMPILE_OPTIONS -Wno-mismatched-new-delete)
endif()
argonaut_test(phonemes_trust_test SOURCES trust_test.cpp LIBS argonaut::phonemes)
argonaut_test(phonemes_snr_test SOURCES snr_test.cpp LIBS argonaut::phonemes)
