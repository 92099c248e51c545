# In-memory transports and the stepped clock (SITL and tests). Every .cpp here belongs to
# gatsbi_sim; headers-only pieces (stepped_clock.hpp) need nothing listed.
file(GLOB gatsbi_sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(gatsbi_sim STATIC ${gatsbi_sim_sources})
target_link_libraries(gatsbi_sim PUBLIC gatsbi_exec)
