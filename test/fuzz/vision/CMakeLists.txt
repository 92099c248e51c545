gatsbi_fuzzer(fuzz_vision_model SOURCES fuzz_vision_model.cpp LIBS gatsbi_vision CORPUS test/fuzz/vision/model_corpus)
gatsbi_fuzzer(fuzz_vision_image SOURCES fuzz_vision_image.cpp LIBS gatsbi_vision CORPUS test/fuzz/vision/image_corpus)
# The program that generated the committed seed corpora (see make_seeds.cpp).
add_executable(vision_fuzz_seeds make_seeds.cpp)
target_link_libraries(vision_fuzz_seeds PRIVATE gatsbi_vision)
