# drivers/linux transports on loopback UDP and pty pairs, and the drivers/sim memory transports
# that stand in for them. Each binary counts global operator new (gatsbi_alloc_counter) to check
# that the per-datagram / per-byte paths do not allocate.
gatsbi_test(linux_udp_socket_test
  SOURCES udp_socket_test.cpp
  LIBS gatsbi_linux gatsbi_alloc_counter)
gatsbi_test(linux_serial_port_test
  SOURCES serial_port_test.cpp
  LIBS gatsbi_linux)
gatsbi_test(sim_memory_transport_test
  SOURCES memory_transport_test.cpp
  LIBS gatsbi_sim gatsbi_alloc_counter)
gatsbi_test(linux_background_sync_test
  SOURCES background_sync_test.cpp
  LIBS gatsbi_linux)
