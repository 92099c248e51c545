#pragma once
// A configuration problem: which key, and what is wrong with it, in words an operator can act on
// ("view.cone_deg: 95 is out of range [0, 89] deg"). Loaders collect every problem, never stop at
// the first, and never throw.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace gatsbi::config {

struct Problem {
  std::string key;      // "view.cone_deg", "task[2].rate_hz"; empty for syntax errors
  std::string message;  // "95 is out of range [0, 89] deg"
  std::uint32_t line = 0;    // 1-based position in the file, 0 when unknown
  std::uint32_t column = 0;
};

// One line, no newline: "<source>: <key>: <message>", or "<source>:<line>:<column>: <message>"
// for a problem that has no key (a syntax error).
std::string formatProblem(std::string_view source, const Problem& problem);

// Every problem, one line each, each ending in '\n'.
std::string formatProblems(std::string_view source, std::span<const Problem> problems);

// A file with a great many problems lists the first kMaxProblems and then one line saying how
// many more there were, so a garbage file cannot produce unbounded output.
inline constexpr std::size_t kMaxProblems = 100;

// Configuration texts longer than this are refused before parsing.
inline constexpr std::size_t kMaxConfigBytes = 1024 * 1024;

}  // namespace gatsbi::config
