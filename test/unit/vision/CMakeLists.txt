gatsbi_test(vision_quant_test SOURCES quant_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_kernel_test SOURCES kernel_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_model_test SOURCES model_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_detect_test SOURCES detect_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_image_test SOURCES image_test.cpp LIBS gatsbi_vision)
# Golden tests on the committed model and the validation split (JPEG decoding from tools/crackdet).
if(TARGET gatsbi_crack_imageio)
  gatsbi_test(vision_engine_test SOURCES engine_test.cpp LIBS gatsbi_vision gatsbi_crack_imageio gatsbi_alloc_counter)
endif()
