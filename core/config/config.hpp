#pragma once
// Loading and checking the parameter file (config/companion.toml, config/sitl.toml).
// core/ reads no files: the caller hands the text and a name for it (usually the path), and gets
// typed Params plus every problem found. Params is only meaningful when ok().
#include <string>
#include <string_view>
#include <vector>

#include "core/config/params.hpp"
#include "core/config/problem.hpp"

namespace gatsbi::config {

struct LoadResult {
  Params params;                  // schema defaults, overridden by every valid value in the file
  std::vector<Problem> problems;  // empty when the configuration is valid
  bool ok() const { return problems.empty(); }
};

// Parses and validates a TOML text. Every key must be in the schema (unknown keys and unknown
// sections are problems), every value must have the schema's type and lie in its range, and the
// cross-field rules must hold. A missing key takes its default; an empty text is valid.
LoadResult loadConfig(std::string_view toml_text, std::string_view source_name);

// The effective configuration as TOML, every key listed; loadConfig() of it gives `params`
// back exactly. Meant for the flight log, so a run records what it flew with.
std::string renderConfigToml(const Params& params);

// A path named inside a configuration file (exec.schedule_file, mavlink.signing_key_file) is
// relative to that file's folder: resolveBeside("config/companion.toml", "schedule.toml") is
// "config/schedule.toml". Absolute paths and an empty `path` come back unchanged. Pure string
// work: no file system access.
std::string resolveBeside(std::string_view config_path, std::string_view path);

// docs/parameters.md: every section, parameter, cross-field rule and schedule field, generated
// from the schema (tools/paramdoc prints it; a test keeps the committed file equal to it).
std::string renderParameterDoc();

}  // namespace gatsbi::config
