#pragma once
// Small file-system helpers for start-up (configuration, key files, run folders). Errors are
// returned as text naming the path and the OS reason; nothing throws.
#include <cstddef>
#include <optional>
#include <string>

namespace gatsbi::linux_io {

struct FileText {
  std::optional<std::string> text;  // empty optional on failure
  std::string error;                // "cannot open config/x.toml: No such file or directory"
};

// Reads a whole regular file of at most max_bytes.
FileText readTextFile(const std::string& path, std::size_t max_bytes);

// mkdir -p; empty string on success, else the reason.
std::string makeDirectories(const std::string& path);

}  // namespace gatsbi::linux_io

namespace gatsbi::linux_io {
// The first "<dir>/<stem>-NNNN<ext>" that does not exist yet (NNNN from 0001), so every run of
// the executive gets a new flight log and never appends to an old one. Empty when 9999 exist.
std::string nextFreePath(const std::string& dir, const std::string& stem, const std::string& ext);
}  // namespace gatsbi::linux_io
