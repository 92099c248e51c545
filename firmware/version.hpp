#pragma once
// What `gatsbi --version` prints: version, build type, target and linkage.
#include <string>

namespace gatsbi::firmware {

struct VersionInfo {
  const char* version;     // project version and git description at configure time
  const char* build_type;  // CMAKE_BUILD_TYPE
  const char* target;      // preset target name (x86_64-linux, aarch64-linux, ...)
  bool built_static;       // linked with -static
};

VersionInfo versionInfo();
// True when the running process has no dynamic loader (AT_BASE is 0): checked, not assumed.
bool runningStatic();
std::string versionLine();

}  // namespace gatsbi::firmware
