#pragma once
// Each subcommand lives in its own file; argv[0] is the subcommand name.
namespace gatsbi::tools {
int decodeVlp16Main(int argc, char** argv);
int decodeMavlinkMain(int argc, char** argv);
}  // namespace gatsbi::tools
