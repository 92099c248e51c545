# Host-only JPEG / PNG decoding for the vision benchmark and tests (toolchain/packages.extra lists
# libjpeg-dev and libpng-dev). The trainer and quantizer are Python (train.py, export.py).
find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
add_library(gatsbi_crack_imageio STATIC imageio.cpp)
target_link_libraries(gatsbi_crack_imageio PUBLIC gatsbi_vision JPEG::JPEG PNG::PNG)
