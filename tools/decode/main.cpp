// gatsbi-decode: decode a sensor capture or an autopilot stream with the flight decoders, so an
// integrator can check their own device against what the executive will see.
#include <cstdio>
#include <cstring>

#include "tools/decode/commands.hpp"

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "vlp16") == 0) return gatsbi::tools::decodeVlp16Main(argc - 1, argv + 1);
  if (argc >= 2 && std::strcmp(argv[1], "mavlink") == 0) return gatsbi::tools::decodeMavlinkMain(argc - 1, argv + 1);
  std::fprintf(stderr,
               "usage: gatsbi-decode vlp16 FILE            (pcap or concatenated 1206-byte payloads; CSV on stdout)\n"
               "       gatsbi-decode mavlink FILE [--tlog] (one JSON object of frame counts on stdout)\n");
  return 2;
}
