argonaut_test(phonemes_unit_test SOURCES alphabet_test.cpp profile_test.cpp coding_test.cpp
              LIBS argonaut::phonemes)
target_include_directories(phonemes_unit_test PRIVATE ${PROJECT_SOURCE_DIR}/phonemes/src)
find_package(FEC REQUIRED)
target_link_libraries(phonemes_unit_test PRIVATE FEC::fec)
argonaut_test(phonemes_roundtrip_test SOURCES roundtrip_test.cpp LIBS argonaut::phonemes)
argonaut_test(phonemes_channel_test SOURCES channel_test.cpp LIBS argonaut::phonemes LABELS integration)
argonaut_test(phonemes_robustness_test SOURCES robustness_test.cpp LIBS argonaut::phonemes)
# Allocation counting with the malloc replacement (label alloc; not in the ASan build).
argonaut_alloc_test(phonemes_alloc_test SOURCES nomalloc_test.cpp LIBS argonaut::phonemes)
argonaut_test(phonemes_trust_test SOURCES trust_test.cpp LIBS argonaut::phonemes)
argonaut_test(phonemes_snr_test SOURCES snr_test.cpp LIBS argonaut::phonemes)
argonaut_test(phonemes_link_test SOURCES link_test.cpp LIBS argonaut::phonemes)
argonaut_test(phonemes_link_audio_test SOURCES link_audio_test.cpp LIBS argonaut::phonemes)
