#pragma once
// Reader for GTSP-LIB text (the TSPLIB format plus GTSP_SETS / GTSP_SET_SECTION), as distributed
// with GLKH. Text in, a problem description out; core/ reads no files, the caller does.
//
// Bad input never crashes: the reader returns Status::kParseError with the 1-based line and a
// reason. Memory: the problem's vectors grow with the input (explicit weights are kept as read,
// never expanded), DIMENSION is capped at kMaxDimension, so a short text cannot make it
// allocate much. This is load-time code; the solver's no-allocation rule starts at load().
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/gtsp/instance.hpp"
#include "core/gtsp/types.hpp"

namespace gatsbi::gtsp {

enum class EdgeWeightType : std::uint8_t { kUnknown, kEuc2d, kCeil2d, kAtt, kGeo, kGeom, kExplicit };
enum class EdgeWeightFormat : std::uint8_t { kNone, kFunction, kFullMatrix, kLowerDiagRow, kUpperDiagRow, kUpperRow, kLowerRow };

inline constexpr std::int32_t kMaxDimension = 200000;

struct GtspLibProblem {
  std::string name;
  std::string type;  // GTSP, AGTSP, TSP, ... as written
  std::int32_t dimension = 0;
  std::int32_t set_count = 0;
  EdgeWeightType weight_type = EdgeWeightType::kUnknown;
  EdgeWeightFormat weight_format = EdgeWeightFormat::kNone;
  std::vector<double> x;  // NODE_COORD_SECTION, by 0-based vertex
  std::vector<double> y;
  std::vector<double> weights;  // EDGE_WEIGHT_SECTION, in file order
  std::vector<std::int32_t> set_of;  // 0-based set of each 0-based vertex

  // The TSPLIB cost of the edge i -> j (0-based), by the file's EDGE_WEIGHT_TYPE rule.
  Cost cost(std::int32_t i, std::int32_t j) const;
};

struct ParseError {
  std::size_t line = 0;  // 1-based line where reading stopped
  const char* reason = "";
};

Status parseGtspLib(std::string_view text, GtspLibProblem& out, ParseError* error = nullptr);

// Fills a kPartition instance (vertex v = GTSP-LIB node v+1, cluster c = set c+1) with every
// cost computed; kCapacityExceeded when the instance's capacity is too small.
Status buildInstance(const GtspLibProblem& problem, Instance& out);

const char* toString(EdgeWeightType t);

}  // namespace gatsbi::gtsp
