gatsbi_test(vision_quant_test SOURCES quant_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_kernel_test SOURCES kernel_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_model_test SOURCES model_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_detect_test SOURCES detect_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_image_test SOURCES image_test.cpp LIBS gatsbi_vision)
gatsbi_test(vision_defects_test SOURCES defects_test.cpp LIBS gatsbi_vision gatsbi_alloc_counter)
# Golden tests on the committed model and the validation split (JPEG decoding from tools/crackdet).
if(TARGET gatsbi_crack_imageio)
  gatsbi_test(vision_engine_test SOURCES engine_test.cpp LIBS gatsbi_vision gatsbi_crack_imageio gatsbi_alloc_counter)
endif()
# gatsbi-log's defect table (host tools).
if(TARGET gatsbi_log_tool)
  gatsbi_test(vision_defects_csv_test SOURCES defects_csv_test.cpp LIBS gatsbi_vision gatsbi_log_tool)
endif()
# firmware/detector_setup.cpp, compiled in here until gatsbi_firmware lists it (then link that).
if(TARGET gatsbi_config AND TARGET gatsbi_linux)
  gatsbi_test(vision_detector_setup_test SOURCES detector_setup_test.cpp ${PROJECT_SOURCE_DIR}/firmware/detector_setup.cpp
              LIBS gatsbi_vision gatsbi_config gatsbi_linux)
endif()
