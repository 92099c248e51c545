// gatsbi-bench vision: the crack detector (core/vision) on images with pixel masks.
//
//   gatsbi-bench vision --images DIR[,DIR…] --masks DIR[,DIR…] [--list FILE[,FILE…]]
//                       [--model FILE (default: the committed models/crackdet-v1.gcm)] [--isa scalar|avx2|avx-vnni|avx512-vnni] --json FILE
//
// Each image DIR pairs with the mask DIR (and optional stem list) at the same position; masks are
// PNG with the image's stem, crack where value > 127. Both the int8 and the float path run on
// every image, one thread. Pixel F1 with a 2-pixel tolerance: a predicted crack pixel counts as
// correct when a true crack pixel lies within Euclidean distance 2 of it (precision), a true crack
// pixel as found when a predicted one lies within distance 2 (recall); counts are summed over the
// set. Agreement: the share of pixels where the int8 and float decisions are equal. Timing: the
// median per-frame wall time over 544×384 frames (begin + step with an unlimited budget).
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "core/vision/engine.hpp"
#include "core/vision/model.hpp"
#include "tools/bench/bench.hpp"
#include "tools/crackdet/imageio.hpp"

namespace gatsbi::bench {
namespace {

using vision::Engine;
using vision::Precision;

constexpr int kToleranceRadiusPx = 2;
constexpr std::uint32_t kTimedWidthPx = 544;
constexpr std::uint32_t kTimedHeightPx = 384;

std::vector<std::string> splitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = s.find(',', start);
    out.push_back(s.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

struct Counts {
  std::uint64_t pred = 0, pred_near = 0, truth = 0, truth_near = 0;
  void add(const Counts& o) {
    pred += o.pred;
    pred_near += o.pred_near;
    truth += o.truth;
    truth_near += o.truth_near;
  }
  double precision() const { return pred ? static_cast<double>(pred_near) / pred : 0.0; }
  double recall() const { return truth ? static_cast<double>(truth_near) / truth : 0.0; }
  double f1() const {
    const double p = precision(), r = recall();
    return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
  }
};

void dilate(const std::vector<std::uint8_t>& m, int w, int h, std::vector<std::uint8_t>& out) {
  out.assign(m.size(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!m[static_cast<std::size_t>(y) * w + x]) continue;
      for (int dy = -kToleranceRadiusPx; dy <= kToleranceRadiusPx; ++dy) {
        for (int dx = -kToleranceRadiusPx; dx <= kToleranceRadiusPx; ++dx) {
          if (dx * dx + dy * dy > kToleranceRadiusPx * kToleranceRadiusPx) continue;
          const int yy = y + dy, xx = x + dx;
          if (yy >= 0 && yy < h && xx >= 0 && xx < w) out[static_cast<std::size_t>(yy) * w + xx] = 1;
        }
      }
    }
  }
}

Counts score(const std::vector<std::uint8_t>& pred, const std::vector<std::uint8_t>& truth, int w, int h) {
  std::vector<std::uint8_t> dp, dt;
  dilate(pred, w, h, dp);
  dilate(truth, w, h, dt);
  Counts c;
  for (std::size_t i = 0; i < pred.size(); ++i) {
    c.pred += pred[i];
    c.pred_near += pred[i] & dt[i];
    c.truth += truth[i];
    c.truth_near += truth[i] & dp[i];
  }
  return c;
}

// Full-resolution decision map (nearest from the output map, as the detector's boxes use it).
void decisions(const Engine& e, int w, int h, std::vector<std::uint8_t>& out) {
  out.assign(static_cast<std::size_t>(w) * h, 0);
  const int d = e.outputDown();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) out[static_cast<std::size_t>(y) * w + x] = e.crack(x / d, y / d) ? 1 : 0;
  }
}

double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Wall time of one frame (ms); cpu_ms gets this thread's CPU time for it (the machine is shared:
// CPU time is what the frame costs, wall time also counts waiting for the core).
double runMs(Engine& e, const vision::ImageView& img, Precision p, double& cpu_ms) {
  const double c0 = threadCpuMs();
  const auto t0 = std::chrono::steady_clock::now();
  if (e.begin(img, p) != vision::EngineError::kOk) return -1.0;
  exec::Budget budget = exec::Budget::unlimited();
  e.step(budget);
  const auto t1 = std::chrono::steady_clock::now();
  cpu_ms = threadCpuMs() - c0;
  return std::chrono::duration<double, std::milli>(t1 - t0).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::string loadAvg() {
  std::ifstream in("/proc/loadavg");
  std::string a;
  in >> a;
  return a.empty() ? "-1" : a;
}

}  // namespace

int runVision(const Args& args) {
  const std::string images_opt = args.option("--images"), masks_opt = args.option("--masks");
  const std::string json_path = args.option("--json");
#ifndef GATSBI_VISION_MODEL
#define GATSBI_VISION_MODEL "models/crackdet-v1.gcm"
#endif
  const std::string model_path = args.option("--model", GATSBI_VISION_MODEL);
  if (images_opt.empty() || masks_opt.empty()) {
    std::fprintf(stderr, "usage: gatsbi-bench vision --images DIR[,DIR] --masks DIR[,DIR] [--list FILE[,FILE]] "
                         "[--model FILE] [--isa NAME] --json FILE\n");
    return 2;
  }
  const auto image_dirs = splitCommas(images_opt), mask_dirs = splitCommas(masks_opt);
  const auto lists = splitCommas(args.option("--list"));
  if (image_dirs.size() != mask_dirs.size()) {
    std::fprintf(stderr, "vision: --images and --masks need the same number of folders\n");
    return 2;
  }

  std::vector<std::uint8_t> model_bytes;
  std::string err;
  if (!vision::host::readFile(model_path, model_bytes, err)) {
    std::fprintf(stderr, "vision: %s\n", err.c_str());
    return 2;
  }
  vision::Model model;
  if (const auto e = model.parse(model_bytes); e != vision::ModelError::kOk) {
    std::fprintf(stderr, "vision: %s: %s\n", model_path.c_str(), std::string(vision::toString(e)).c_str());
    return 2;
  }
  vision::EngineConfig cfg;
  cfg.max_width_px = 1024;
  cfg.max_height_px = 1024;
  cfg.float_path = true;
  const std::string isa_name = args.option("--isa");
  if (!isa_name.empty()) {
    bool found = false;
    for (auto isa : {vision::KernelIsa::kScalar, vision::KernelIsa::kAvx2, vision::KernelIsa::kAvxVnni,
                     vision::KernelIsa::kAvx512Vnni}) {
      if (isa_name == vision::toString(isa)) {
        cfg.isa = isa;
        cfg.force_isa = true;
        found = true;
      }
    }
    if (!found) {
      std::fprintf(stderr, "vision: unknown --isa %s\n", isa_name.c_str());
      return 2;
    }
  }
  Engine engine;
  if (const auto e = engine.configure(model, cfg); e != vision::EngineError::kOk) {
    std::fprintf(stderr, "vision: %s\n", std::string(vision::toString(e)).c_str());
    return 2;
  }
  JsonLines json(json_path);
  if (!json.ok()) {
    std::fprintf(stderr, "vision: cannot write %s\n", json_path.c_str());
    return 2;
  }

  Counts total_q, total_f;
  std::uint64_t agree = 0, pixels = 0;
  std::vector<double> ms_q, ms_f, cpu_q, cpu_f;
  int images = 0, refused = 0;
  std::vector<std::uint8_t> pred_q, pred_f, truth;
  for (std::size_t s = 0; s < image_dirs.size(); ++s) {
    std::set<std::string> wanted;
    const bool use_list = s < lists.size() && !lists[s].empty() && lists[s] != "-";
    if (use_list) {
      std::ifstream in(lists[s]);
      if (!in) {
        std::fprintf(stderr, "vision: cannot read list %s\n", lists[s].c_str());
        return 2;
      }
      for (std::string line; std::getline(in, line);) {
        if (!line.empty()) wanted.insert(line);
      }
    }
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(image_dirs[s], ec)) {
      const auto ext = entry.path().extension().string();
      if (ext != ".jpg" && ext != ".jpeg" && ext != ".png" && ext != ".ppm") continue;
      if (use_list && !wanted.count(entry.path().stem().string())) continue;
      files.push_back(entry.path());
    }
    if (ec) {
      std::fprintf(stderr, "vision: cannot list %s\n", image_dirs[s].c_str());
      return 2;
    }
    std::sort(files.begin(), files.end());
    for (const auto& path : files) {
      vision::host::RgbImage img;
      vision::host::GreyImage mask;
      const std::string stem = path.stem().string();
      if (!vision::host::loadRgb(path.string(), img, err) ||
          !vision::host::loadGreyPng((std::filesystem::path(mask_dirs[s]) / (stem + ".png")).string(), mask, err)) {
        std::fprintf(stderr, "vision: skip %s: %s\n", stem.c_str(), err.c_str());
        ++refused;
        continue;
      }
      if (mask.width_px != img.width_px || mask.height_px != img.height_px) {
        std::fprintf(stderr, "vision: skip %s: mask size differs\n", stem.c_str());
        ++refused;
        continue;
      }
      const int w = static_cast<int>(img.width_px), h = static_cast<int>(img.height_px);
      double cq_ms = 0.0, cf_ms = 0.0;
      const double tq = runMs(engine, img.view(), Precision::kInt8, cq_ms);
      if (tq < 0) {
        std::fprintf(stderr, "vision: skip %s: %s\n", stem.c_str(),
                     std::string(vision::toString(engine.imageError())).c_str());
        ++refused;
        continue;
      }
      decisions(engine, w, h, pred_q);
      const double tf = runMs(engine, img.view(), Precision::kFloat, cf_ms);
      decisions(engine, w, h, pred_f);
      truth.resize(mask.value.size());
      for (std::size_t i = 0; i < truth.size(); ++i) truth[i] = mask.value[i] > 127 ? 1 : 0;
      const Counts cq = score(pred_q, truth, w, h), cf = score(pred_f, truth, w, h);
      total_q.add(cq);
      total_f.add(cf);
      std::uint64_t a = 0;
      for (std::size_t i = 0; i < pred_q.size(); ++i) a += pred_q[i] == pred_f[i];
      agree += a;
      pixels += pred_q.size();
      if (img.width_px == kTimedWidthPx && img.height_px == kTimedHeightPx) {
        ms_q.push_back(tq);
        ms_f.push_back(tf);
        cpu_q.push_back(cq_ms);
        cpu_f.push_back(cf_ms);
      }
      ++images;
      char line[512];
      std::snprintf(line, sizeof line,
                    "{\"image\": \"%s\", \"width\": %d, \"height\": %d, \"f1_float\": %.4f, \"f1_int8\": %.4f, "
                    "\"agreement\": %.5f, \"ms_int8\": %.3f, \"ms_float\": %.3f}",
                    stem.c_str(), w, h, cf.f1(), cq.f1(), static_cast<double>(a) / pred_q.size(), tq, tf);
      json.line(line);
    }
  }
  if (images == 0) {
    std::fprintf(stderr, "vision: no images evaluated\n");
    return 2;
  }
  const double mq = median(ms_q), mf = median(ms_f), cq = median(cpu_q), cf = median(cpu_f);
  const double agreement = static_cast<double>(agree) / static_cast<double>(pixels);
  std::printf("vision: %d images (%d refused), model %s (%u parameters), int8 kernels %s\n", images, refused,
              model_path.c_str(), model.paramCount(), std::string(vision::toString(engine.isa())).c_str());
  std::printf("  float: F1 %.4f (P %.4f R %.4f)\n", total_f.f1(), total_f.precision(), total_f.recall());
  std::printf("  int8 : F1 %.4f (P %.4f R %.4f)\n", total_q.f1(), total_q.precision(), total_q.recall());
  std::printf("  int8/float decision agreement %.5f\n", agreement);
  std::printf("  ms per %ux%u frame (median of %zu, one thread): int8 %.3f, float %.3f, float/int8 %.2fx; load %s\n",
              kTimedWidthPx, kTimedHeightPx, ms_q.size(), mq, mf, mq > 0 ? mf / mq : 0.0, loadAvg().c_str());
  std::printf("  thread CPU ms per frame (median): int8 %.3f, float %.3f, float/int8 %.2fx\n", cq, cf,
              cq > 0 ? cf / cq : 0.0);
  char line[768];
  std::snprintf(line, sizeof line,
                "{\"suite\": \"vision\", \"f1_float\": %.4f, \"f1_int8\": %.4f, \"agreement\": %.5f, "
                "\"ms_per_frame_int8\": %.3f, \"ms_per_frame_float\": %.3f, \"precision_int8\": %.4f, "
                "\"recall_int8\": %.4f, \"precision_float\": %.4f, \"recall_float\": %.4f, \"images\": %d, "
                "\"refused\": %d, \"timed_frames\": %zu, \"speedup\": %.3f, \"isa\": \"%s\", \"load_avg\": %s, "
                "\"cpu_ms_per_frame_int8\": %.3f, \"cpu_ms_per_frame_float\": %.3f}",
                total_f.f1(), total_q.f1(), agreement, mq, mf, total_q.precision(), total_q.recall(),
                total_f.precision(), total_f.recall(), images, refused, ms_q.size(), mq > 0 ? mf / mq : 0.0,
                std::string(vision::toString(engine.isa())).c_str(), loadAvg().c_str(), cq, cf);
  json.line(line);
  return 0;
}

}  // namespace gatsbi::bench
