// gatsbi-bench gtsp: runs the anytime GTSP solver on every GTSP-LIB instance of a folder with a
// time budget per instance and compares with the best known tour lengths (best_known.tsv).
//
//   gatsbi-bench gtsp --dir DIR --budget-ms B [--max-nodes N] [--only NAME,NAME...]
//                     [--glns45] [--seed S] [--work-units W] [--tours OUTDIR] [--first-repeats R]
//                     [--neighbours K] [--temperature T] [--temperature-end F] ... --json FILE
//
// One JSON line per instance {"instance","n","m","best_known","cost","gap_pct","first_tour_ms",
// "ms",...} and a summary {"suite":"gtsp","instances","mean_gap_pct","max_gap_pct","budget_ms",...}.
// The clock starts before Solver::load() (which copies the matrix and builds candidate lists):
// first_tour_ms includes load() (load_ms) and the construction (construct_ms);
// reading and costing the file is not timed. --work-units replaces the deadline by a work-unit
// budget (reproducible runs); --glns45 keeps the 45 instances the GLNS papers report on.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/exec/budget.hpp"
#include "core/gtsp/gtsplib.hpp"
#include "core/gtsp/instance.hpp"
#include "core/gtsp/solver.hpp"
#include "drivers/linux/monotonic_clock.hpp"
#include "tools/bench/bench.hpp"

namespace gatsbi::bench {
namespace {

namespace fs = std::filesystem;
using gtsp::Status;

constexpr int kDefaultMaxNodes = 1200;

struct Known {
  double best = 0.0;
  bool glns45 = false;
};

std::map<std::string, Known> readBestKnown(const fs::path& file) {
  std::map<std::string, Known> out;
  std::ifstream in(file);
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      header = false;
      continue;
    }
    std::vector<std::string> cols;
    std::stringstream ss(line);
    std::string col;
    while (std::getline(ss, col, '\t')) cols.push_back(col);
    if (cols.size() < 4) continue;
    Known k;
    k.best = std::atof(cols[3].c_str());
    k.glns45 = cols.size() >= 8 && cols[7].rfind("yes", 0) == 0;
    out[cols[0]] = k;
  }
  return out;
}

bool readFile(const fs::path& p, std::string& out) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  out = ss.str();
  return true;
}

std::string fmt(double v, int decimals) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

bool writeTour(const fs::path& file, const std::string& name, std::span<const gtsp::VertexId> tour, double cost) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) return false;
  std::fprintf(f, "NAME : %s.tour\nCOMMENT : Length = %.0f (gatsbi-bench gtsp)\nTYPE : TOUR\nDIMENSION : %zu\nTOUR_SECTION\n",
               name.c_str(), cost, tour.size());
  for (gtsp::VertexId v : tour) std::fprintf(f, "%d\n", v + 1);
  std::fprintf(f, "-1\nEOF\n");
  return std::fclose(f) == 0;
}

struct Job {
  std::string name;
  fs::path path;
  gtsp::GtspLibProblem problem;
};

}  // namespace

int runGtsp(const Args& args) {
  const std::string dir = args.option("--dir");
  const std::string budget_text = args.option("--budget-ms");
  if (dir.empty() || (budget_text.empty() && args.option("--work-units").empty())) {
    std::fprintf(stderr, "gatsbi-bench gtsp: --dir DIR and --budget-ms B are required\n");
    return 2;
  }
  const double budget_ms = budget_text.empty() ? 0.0 : std::atof(budget_text.c_str());
  const long long work_units = std::atoll(args.option("--work-units", "0").c_str());
  const int max_nodes = std::atoi(args.option("--max-nodes", std::to_string(kDefaultMaxNodes)).c_str());
  const std::uint64_t seed = std::strtoull(args.option("--seed", "1").c_str(), nullptr, 10);
  const bool glns45 = args.flag("--glns45");
  const int first_repeats = std::max(1, std::atoi(args.option("--first-repeats", "1").c_str()));
  const std::string tours_dir = args.option("--tours");
  std::set<std::string> only;
  {
    std::stringstream ss(args.option("--only"));
    std::string name;
    while (std::getline(ss, name, ',')) {
      if (!name.empty()) only.insert(name);
    }
  }
  JsonLines json(args.option("--json"));
  if (!json.ok()) {
    std::fprintf(stderr, "gatsbi-bench gtsp: cannot write %s\n", args.option("--json").c_str());
    return 2;
  }
  if (!tours_dir.empty()) {
    std::error_code ec;
    fs::create_directories(tours_dir, ec);
    if (ec) {
      std::fprintf(stderr, "gatsbi-bench gtsp: cannot create %s\n", tours_dir.c_str());
      return 2;
    }
  }
  const auto known = readBestKnown(fs::path(dir) / "best_known.tsv");

  // Parse what is selected; keep the instances within --max-nodes, smallest first.
  std::vector<std::unique_ptr<Job>> jobs;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file() || e.path().extension() != ".gtsp") continue;
    const std::string name = e.path().stem().string();
    if (!only.empty() && only.count(name) == 0) continue;
    const auto k = known.find(name);
    if (glns45 && (k == known.end() || !k->second.glns45)) continue;
    std::string text;
    if (!readFile(e.path(), text)) {
      std::fprintf(stderr, "%s: cannot read\n", name.c_str());
      continue;
    }
    auto job = std::make_unique<Job>();
    job->name = name;
    job->path = e.path();
    gtsp::ParseError perr;
    if (gtsp::parseGtspLib(text, job->problem, &perr) != Status::kOk) {
      std::fprintf(stderr, "%s: line %zu: %s\n", name.c_str(), perr.line, perr.reason);
      continue;
    }
    if (job->problem.dimension > max_nodes) continue;
    jobs.push_back(std::move(job));
  }
  if (ec) {
    std::fprintf(stderr, "gatsbi-bench gtsp: cannot list %s\n", dir.c_str());
    return 2;
  }
  std::sort(jobs.begin(), jobs.end(), [](const auto& a, const auto& b) {
    return a->problem.dimension != b->problem.dimension ? a->problem.dimension < b->problem.dimension : a->name < b->name;
  });
  if (jobs.empty()) {
    std::fprintf(stderr, "gatsbi-bench gtsp: no instance selected in %s\n", dir.c_str());
    return 2;
  }
  gtsp::Capacity cap;
  for (const auto& j : jobs) {
    cap.max_vertices = std::max(cap.max_vertices, j->problem.dimension);
    cap.max_clusters = std::max(cap.max_clusters, j->problem.set_count);
  }
  gtsp::Instance instance(cap);
  gtsp::SolverConfig config;
  config.capacity = cap;
  config.seed = seed;
  // Tuning knobs (defaults are the solver's own).
  config.neighbour_clusters = std::atoi(args.option("--neighbours", std::to_string(config.neighbour_clusters)).c_str());
  config.removal_fraction = std::atof(args.option("--removal-fraction", std::to_string(config.removal_fraction)).c_str());
  config.max_removal = std::atoi(args.option("--max-removal", std::to_string(config.max_removal)).c_str());
  config.accept_temperature = std::atof(args.option("--temperature", std::to_string(config.accept_temperature)).c_str());
  config.accept_temperature_end = std::atof(args.option("--temperature-end", std::to_string(config.accept_temperature_end)).c_str());
  config.or_opt = !args.flag("--no-or-opt");
  config.double_bridge = std::atof(args.option("--double-bridge", std::to_string(config.double_bridge)).c_str());
  config.bridge_fraction = std::atof(args.option("--bridge-fraction", std::to_string(config.bridge_fraction)).c_str());
  config.reset_after_per_cluster = std::atof(args.option("--reset-after", std::to_string(config.reset_after_per_cluster)).c_str());
  config.restart_after_per_cluster = std::atof(args.option("--restart-after", std::to_string(config.restart_after_per_cluster)).c_str());
  gtsp::Solver solver(config);
  linux_io::MonotonicClock clock;

  std::printf("%-14s %6s %5s %12s %12s %9s %9s %8s %9s %10s %7s\n", "instance", "n", "m", "best_known", "cost", "gap_%",
              "first_ms", "load_ms", "ms", "iters", "Mwork");
  double gap_sum = 0.0, gap_max = 0.0;
  int counted = 0, at_best = 0, failures = 0;
  double first_max_ms = 0.0;
  for (const auto& job : jobs) {
    const Status built = gtsp::buildInstance(job->problem, instance);
    if (built != Status::kOk) {
      std::fprintf(stderr, "%s: %s\n", job->name.c_str(), gtsp::toString(built));
      ++failures;
      continue;
    }
    // --first-repeats R: load and build the first tour R times and report the fastest (a shared
    // machine's scheduling noise only ever adds time); the search then runs from the last one.
    exec::TimeUs best_load_us = 0, best_first_us = 0, t0 = 0, t1 = 0;
    Status loaded = Status::kOk;
    for (int rep = 0; rep < first_repeats && loaded == Status::kOk; ++rep) {
      solver.reseed(seed);
      t0 = clock.nowUs();
      loaded = solver.load(instance);
      if (loaded != Status::kOk) break;
      const exec::TimeUs t_loaded = clock.nowUs();
      exec::Budget first = exec::Budget::work(0);
      solver.solve(first);
      t1 = clock.nowUs();
      if (rep == 0 || t1 - t0 < best_first_us) {
        best_first_us = t1 - t0;
        best_load_us = t_loaded - t0;
      }
    }
    if (loaded != Status::kOk) {
      std::fprintf(stderr, "%s: %s\n", job->name.c_str(), gtsp::toString(loaded));
      ++failures;
      continue;
    }
    t0 = t1 - best_first_us;
    exec::Budget budget = work_units > 0
                              ? exec::Budget(budget_ms > 0 ? &clock : nullptr,
                                             budget_ms > 0 ? t0 + static_cast<exec::TimeUs>(budget_ms * 1000.0) : exec::Budget::kNoDeadline,
                                             static_cast<std::uint64_t>(work_units))
                              : exec::Budget::until(clock, t0 + static_cast<exec::TimeUs>(budget_ms * 1000.0));
    const gtsp::SolveResult r = solver.solve(budget);
    const exec::TimeUs t2 = clock.nowUs();
    const double cost = instance.tourCost(r.tour);
    const bool feasible = instance.checkTour(r.tour) == Status::kOk;
    const auto k = known.find(job->name);
    const double best_known = k != known.end() ? k->second.best : 0.0;
    const double gap = best_known > 0 ? 100.0 * (cost - best_known) / best_known : 0.0;
    const double first_ms = static_cast<double>(best_first_us) / 1000.0;
    const double load_ms = static_cast<double>(best_load_us) / 1000.0;
    const double ms = static_cast<double>(t2 - t0) / 1000.0;
    if (!feasible) ++failures;
    if (best_known > 0 && feasible) {
      gap_sum += gap;
      gap_max = std::max(gap_max, gap);
      ++counted;
      if (cost <= best_known) ++at_best;
    }
    first_max_ms = std::max(first_max_ms, first_ms);
    std::printf("%-14s %6d %5d %12.0f %12.0f %9.3f %9.2f %8.2f %9.1f %10llu %7.1f%s\n", job->name.c_str(), job->problem.dimension,
                job->problem.set_count, best_known, cost, gap, first_ms, load_ms, ms, static_cast<unsigned long long>(r.iterations),
                static_cast<double>(r.work_used) / 1e6, feasible ? "" : "  INFEASIBLE");
    std::fflush(stdout);
    json.line("{\"instance\": \"" + job->name + "\", \"n\": " + std::to_string(job->problem.dimension) +
              ", \"m\": " + std::to_string(job->problem.set_count) + ", \"best_known\": " + fmt(best_known, 0) +
              ", \"cost\": " + fmt(cost, 0) + ", \"gap_pct\": " + fmt(gap, 4) + ", \"first_tour_ms\": " + fmt(first_ms, 3) +
              ", \"load_ms\": " + fmt(load_ms, 3) +
              ", \"construct_ms\": " + fmt(first_ms - load_ms, 3) + ", \"ms\": " + fmt(ms, 1) +
              ", \"work_used\": " + std::to_string(r.work_used) + ", \"feasible\": " + (feasible ? "true" : "false") +
              ", \"iterations\": " + std::to_string(r.iterations) + ", \"symmetric\": " +
              (instance.isSymmetric() ? "true" : "false") + "}");
    if (!tours_dir.empty() && !writeTour(fs::path(tours_dir) / (job->name + ".tour"), job->name, r.tour, cost)) {
      std::fprintf(stderr, "%s: cannot write tour\n", job->name.c_str());
      ++failures;
    }
  }
  const double mean = counted > 0 ? gap_sum / counted : 0.0;
  std::printf("summary: %d instances, mean gap %.4f %%, max gap %.4f %%, at best known %d, max first tour %.2f ms, budget %.0f ms%s\n",
              counted, mean, gap_max, at_best, first_max_ms, budget_ms, failures > 0 ? ", FAILURES" : "");
  json.line("{\"suite\": \"gtsp\", \"instances\": " + std::to_string(counted) + ", \"mean_gap_pct\": " + fmt(mean, 4) +
            ", \"max_gap_pct\": " + fmt(gap_max, 4) + ", \"budget_ms\": " + fmt(budget_ms, 0) +
            ", \"at_best_known\": " + std::to_string(at_best) + ", \"max_first_tour_ms\": " + fmt(first_max_ms, 3) +
            ", \"failures\": " + std::to_string(failures) + ", \"seed\": " + std::to_string(seed) + "}");
  return failures > 0 ? 1 : 0;
}

}  // namespace gatsbi::bench
