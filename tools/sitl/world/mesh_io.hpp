#pragma once
// Scene mesh files: STL (binary and ASCII, our own reader), OBJ, PLY and COLLADA (through assimp).
// Outside input: every rejection returns a reason; nothing here asserts on file content.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tools/sitl/world/result.hpp"
#include "tools/sitl/world/world.hpp"

namespace gatsbi::sitl {

enum class UpAxis : std::uint8_t { kZ, kY };  // kY: mesh point (x, y, z) is placed at (x, −z, y)
Result<UpAxis> parseUpAxis(const std::string& text);

struct MeshLimits {
  std::size_t max_triangles = 5'000'000;     // refuses absurd counts before allocating
  std::size_t max_file_bytes = 512u << 20;   // 512 MiB
  double max_abs_coordinate_m = 100'000.0;   // 100 km: anything larger is a unit mistake
  double max_extent_m = 20'000.0;            // the whole mesh must fit in a 20 km box
};

enum class StlError : std::uint8_t {
  kNone = 0,
  kTooShort,          // fewer than 84 bytes and not ASCII
  kCountMismatch,     // binary: 84 + 50·n ≠ file size
  kTooManyTriangles,  // beyond MeshLimits::max_triangles
  kAsciiSyntax,       // ASCII: unexpected token or a bad number
  kNonFinite,         // NaN or infinity in a vertex
  kCoordinateTooLarge,
  kEmpty,             // no triangle at all
};
const char* toString(StlError e);

struct StlParse {
  StlError error = StlError::kNone;
  std::string detail;  // e.g. "line 17: expected 'vertex'"
  bool ascii = false;
  std::vector<Triangle> triangles;  // all tagged kInfrastructure
};

// Bytes in, triangles out. A file that starts with "solid" but is not valid ASCII STL is read as
// binary when its size matches a binary STL (exporters write "solid" into binary headers too).
StlParse parseStl(std::span<const std::uint8_t> bytes, const MeshLimits& limits = {});

// Checks that a triangle soup is usable as a scene: non-empty, finite, within the coordinate and
// extent limits. Returns the reason of the first violation.
Result<bool> checkMesh(std::span<const Triangle> triangles, const MeshLimits& limits = {});

// Maps from the mesh's frame into the world frame (ENU, z up).
Vec3 meshToWorld(const Vec3& p, UpAxis up);

struct LoadedMesh {
  std::vector<Triangle> triangles;  // world frame, tagged kInfrastructure
  std::string format;               // "stl-binary", "stl-ascii", "obj", "ply", "collada", …
  std::size_t degenerate_dropped = 0;
};

// Reads a mesh file by extension (.stl own reader; .obj .ply .dae and anything assimp reads through
// assimp), maps it to the world frame and checks it.
Result<LoadedMesh> loadMeshFile(const std::string& path, UpAxis up, const MeshLimits& limits = {});

}  // namespace gatsbi::sitl
