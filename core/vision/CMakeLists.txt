# gatsbi_vision: int8 / float crack-detector inference, boxes, georeferencing. Platform-free.
add_library(gatsbi_vision STATIC model.cpp image.cpp engine.cpp kernels_scalar.cpp detect.cpp georef.cpp defects.cpp
            detector_task.cpp)
# SIMD kernels carry per-function target attributes and are picked at run time by CPU feature, so
# the library itself keeps the baseline ISA (x86-64, ARMv8.0). Other architectures build the
# reference kernels only.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(gatsbi_vision PRIVATE kernels_x86.cpp)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  target_sources(gatsbi_vision PRIVATE kernels_neon.cpp)
else()
  target_sources(gatsbi_vision PRIVATE kernels_none.cpp)
endif()
target_link_libraries(gatsbi_vision PUBLIC gatsbi_exec gatsbi_log)
