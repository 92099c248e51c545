#pragma once
// gatsbi-log: flight log to CSV tables, one per record type. The work is a library so that the
// component tests run exactly what the program runs.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>

#include "core/log/reader.hpp"

namespace gatsbi::tools {

inline constexpr int kExitClean = 0;    // clean, or only torn tails
inline constexpr int kExitDamaged = 1;  // tables written, but corrupt regions were skipped
inline constexpr int kExitUnreadable = 2;  // bad usage, unreadable file, not a log, wrong version

struct LogCsvResult {
  int exit_code = kExitUnreadable;
  std::string error;        // one line, when exit_code == kExitUnreadable
  std::string summary;      // one line, otherwise
  std::string warnings;     // one line per corrupt region (the first few), for stderr
  log::ReaderStats stats;
  std::uint64_t unknown_records = 0;    // types this build has no schema for
  std::uint64_t malformed_records = 0;  // known type, payload does not decode
};

// Reads the log in bytes and, when csv_dir is not empty, writes csv_dir/<type>.csv for every
// known record type, plus headers.csv (one row per segment), unknown.csv and damage.csv.
LogCsvResult convertLogToCsv(std::span<const std::uint8_t> bytes, const std::string& log_name,
                             const std::filesystem::path& csv_dir);

// The program: gatsbi-log FILE [--csv DIR]. Prints the summary line to out, reasons to err.
int runGatsbiLog(int argc, const char* const* argv, std::FILE* out, std::FILE* err);

}  // namespace gatsbi::tools
