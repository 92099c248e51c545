// gatsbi-paramdoc: prints docs/parameters.md, rendered from the parameter schema.
//   gatsbi-paramdoc                  print the document on stdout
//   gatsbi-paramdoc --check FILE     exit 0 if FILE equals the document, 1 (with a hint) if not
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "core/config/config.hpp"

namespace {

constexpr int kExitDiffers = 1;
constexpr int kExitUsage = 2;

int usage() {
  std::fprintf(stderr, "usage: gatsbi-paramdoc [--check FILE]\n");
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string doc = gatsbi::config::renderParameterDoc();
  if (argc == 1) {
    std::fwrite(doc.data(), 1, doc.size(), stdout);
    return std::fflush(stdout) == 0 ? 0 : kExitDiffers;
  }
  if (argc != 3 || std::strcmp(argv[1], "--check") != 0) return usage();
  std::ifstream in(argv[2], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "gatsbi-paramdoc: cannot read %s\n", argv[2]);
    return kExitDiffers;
  }
  const std::string committed((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (committed != doc) {
    std::fprintf(stderr,
                 "gatsbi-paramdoc: %s is out of date with the schema in core/config/; regenerate it:\n"
                 "  build/host/tools/gatsbi-paramdoc > docs/parameters.md\n",
                 argv[2]);
    return kExitDiffers;
  }
  return 0;
}
