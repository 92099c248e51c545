# SITL world: geometry, mesh files, voxels and the inspection rule, scenes, and the emulated devices.
if(TARGET gatsbi_sitl_world)
  gatsbi_test(sitl_world_tests
    SOURCES world_test.cpp mesh_io_test.cpp voxels_test.cpp scenes_test.cpp lidar_test.cpp autopilot_test.cpp
            camera_test.cpp link_integration_test.cpp mission_executive_test.cpp labels_test.cpp
    LIBS gatsbi_sitl_world gatsbi_firmware gatsbi_vlp16 gatsbi_mavlink gatsbi_sim)
endif()
