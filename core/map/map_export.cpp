// Exports to a caller's stream: OctoMap's binary tree (.bt, occupancy only, reads as an
// octomap::OcTree and opens in octovis) and a PLY point per leaf coloured by label.
#include <array>
#include <cstring>

#include "core/map/semantic_map.hpp"

namespace gatsbi::map {
namespace {

struct Rgb {
  std::uint8_t r, g, b;
};
// Indexed by Label.
constexpr std::array<Rgb, kLabelCount> kColours = {{
    {0, 0, 0},        // unknown (never written)
    {90, 170, 255},   // F: light blue
    {150, 150, 150},  // O: grey
    {230, 40, 40},    // BN: red
    {40, 200, 70},    // BI: green
}};

}  // namespace

bool SemanticMap::writeBinaryTree(std::ostream& out) const {
  try {
    return tree_.writeBinaryConst(out) && out.good();
  } catch (...) {
    return false;
  }
}

bool SemanticMap::writePly(std::ostream& out, const PlyOptions& options) const {
  // Local classes cannot hold member templates, so one walker both counts and writes.
  struct Walker {
    const SemanticMap& map;
    const PlyOptions& opt;
    std::ostream* sink;  // nullptr: count only
    std::size_t count = 0;
    void emit(const std::int64_t lo[3], std::int64_t size, Label l) {
      ++count;
      if (sink == nullptr) return;
      float xyz[3];
      for (int a = 0; a < 3; ++a) xyz[a] = static_cast<float>((static_cast<double>(lo[a] - kKeyOffset) + 0.5 * static_cast<double>(size)) * map.res_m_);
      const float edge = static_cast<float>(static_cast<double>(size) * map.res_m_);
      const Rgb c = kColours[static_cast<std::size_t>(l)];
      if (opt.binary) {
        char rec[3 * 4 + 4 + 4];
        std::memcpy(rec, xyz, 12);  // the targets are little-endian (x86-64, aarch64)
        rec[12] = static_cast<char>(c.r);
        rec[13] = static_cast<char>(c.g);
        rec[14] = static_cast<char>(c.b);
        rec[15] = static_cast<char>(l);
        std::memcpy(rec + 16, &edge, 4);
        sink->write(rec, sizeof(rec));
      } else {
        *sink << xyz[0] << ' ' << xyz[1] << ' ' << xyz[2] << ' ' << int{c.r} << ' ' << int{c.g} << ' ' << int{c.b} << ' '
              << static_cast<int>(l) << ' ' << edge << '\n';
      }
    }
    void walk(const SemanticNode* node, unsigned depth, const std::int64_t lo[3]) {
      const std::int64_t size = std::int64_t{1} << (kTreeDepth - depth);
      if (opt.region_enu_m) {
        for (int a = 0; a < 3; ++a) {
          const double l = (static_cast<double>(lo[a]) - kKeyOffset) * map.res_m_, h = l + static_cast<double>(size) * map.res_m_;
          if (l > opt.region_enu_m->max_m[a] || h < opt.region_enu_m->min_m[a]) return;
        }
      }
      if (!node->hasAnyChild()) {
        const Label l = map.classify(node);
        if (l == Label::kFree && !opt.include_free) return;
        emit(lo, size, l);
        return;
      }
      if (!opt.include_free && !(node->getLogOdds() >= map.occ_log_)) return;  // nothing occupied below
      const std::int64_t half = size / 2;
      for (unsigned c = 0; c < 8; ++c) {
        if (const SemanticNode* ch = node->child(c)) {
          const std::int64_t clo[3] = {lo[0] + ((c & 1) ? half : 0), lo[1] + ((c & 2) ? half : 0), lo[2] + ((c & 4) ? half : 0)};
          walk(ch, depth + 1, clo);
        }
      }
    }
  };
  try {
    const std::int64_t lo0[3] = {0, 0, 0};
    Walker counter{*this, options, nullptr};
    if (tree_.rootNode() != nullptr) counter.walk(tree_.rootNode(), 0, lo0);
    out << "ply\n" << (options.binary ? "format binary_little_endian 1.0\n" : "format ascii 1.0\n");
    out << "comment gatsbi semantic map, one vertex per leaf at its centre; label 1 F 2 O 3 BN 4 BI; size_m = leaf edge\n";
    out << "element vertex " << counter.count << "\n"
        << "property float x\nproperty float y\nproperty float z\n"
        << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        << "property uchar label\nproperty float size_m\nend_header\n";
    Walker writer{*this, options, &out};
    if (tree_.rootNode() != nullptr) writer.walk(tree_.rootNode(), 0, lo0);
    return out.good();
  } catch (...) {
    return false;
  }
}

}  // namespace gatsbi::map
