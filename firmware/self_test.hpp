#pragma once
// Boot self-test of the geometry stack the planner stands on: an OctoMap tree and an FCL
// collision query against it (through libccd). Run by `gatsbi --self-test` and at start-up;
// proves the statically linked OctoMap + FCL + libccd work on this target.
#include <string>

namespace gatsbi::firmware {

struct SelfTestResult {
  bool ok = false;
  std::string detail;
};

SelfTestResult runGeometrySelfTest();

}  // namespace gatsbi::firmware
