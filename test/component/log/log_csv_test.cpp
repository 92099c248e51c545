// gatsbi-log: CSV tables from a flight log, the summary line and the exit codes.
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "core/log/flight_log.hpp"
#include "tools/log/log_csv.hpp"

namespace gatsbi::tools {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "gatsbi-csv-XXXXXX").string();
    if (mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  fs::path path() const { return path_; }

 private:
  std::string path_;
};

class VectorStorage final : public exec::Storage {
 public:
  exec::IoResult append(std::span<const std::uint8_t> b) override {
    bytes.insert(bytes.end(), b.begin(), b.end());
    return {exec::IoStatus::kOk, b.size()};
  }
  exec::IoStatus flush() override { return exec::IoStatus::kOk; }
  std::vector<std::uint8_t> bytes;
};

std::vector<std::uint8_t> sampleLog() {
  VectorStorage s;
  std::vector<std::uint8_t> buffer(64 * 1024);
  log::FlightLogWriter w(s, buffer, log::LogHeaderInfo{"gatsbi 0.1.0 test", 42, 3});
  w.writeConfig(1, "[log]\nflush_rate_hz = 10\n");
  w.writeText(2, log::Severity::kWarning, "low battery, \"returning\"");
  w.write(3, log::TaskCountersRecord{"map_integrate", 10, 5, 900, 120.5, 1, 0});
  w.write(4, log::TaskCountersRecord{"gtsp", 3, 1000, 40000, 20000.25, 0, 2});
  w.write(5, log::ErrorRecord{17, 2, "link.rx"});
  w.write(6, log::KvRecord{"arena", "used=10,peak=20"});
  const std::uint8_t blob[] = {0x00, 0xAB, 0xFF};
  w.write(7, log::BinaryRecord{9, blob});
  const std::uint8_t odd[] = {1, 2, 3};
  w.append(static_cast<std::uint16_t>(999), 8, odd);                   // a type this build does not know
  w.append(log::RecordType::kError, 9, std::span<const std::uint8_t>(odd, 2));  // known type, too short
  w.flush();
  return s.bytes;
}

std::vector<std::string> linesOf(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

void writeFile(const fs::path& p, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

int runTool(const std::vector<std::string>& args, std::string* out_text = nullptr, std::string* err_text = nullptr) {
  std::vector<const char*> argv = {"gatsbi-log"};
  for (const auto& a : args) argv.push_back(a.c_str());
  std::FILE* out = std::tmpfile();
  std::FILE* err = std::tmpfile();
  const int rc = runGatsbiLog(static_cast<int>(argv.size()), argv.data(), out, err);
  auto slurp = [](std::FILE* f) {
    std::string s;
    std::rewind(f);
    for (int c; (c = std::fgetc(f)) != EOF;) s.push_back(static_cast<char>(c));
    std::fclose(f);
    return s;
  };
  const std::string o = slurp(out);
  const std::string e = slurp(err);
  if (out_text) *out_text = o;
  if (err_text) *err_text = e;
  return rc;
}

TEST(GatsbiLogCsv, OneTablePerRecordTypeWithHeaderRows) {
  TempDir d;
  const auto bytes = sampleLog();
  const LogCsvResult r = convertLogToCsv(bytes, "sample.log", d.path() / "csv");
  ASSERT_EQ(r.exit_code, kExitClean) << r.error;
  EXPECT_EQ(r.stats.records, 9u);
  EXPECT_EQ(r.unknown_records, 1u);
  EXPECT_EQ(r.malformed_records, 1u);

  for (const log::RecordSchema& s : log::recordSchemas()) {
    EXPECT_TRUE(fs::exists(d.path() / "csv" / (std::string(s.name) + ".csv"))) << s.name;
  }
  EXPECT_EQ(linesOf(d.path() / "csv" / "task_counters.csv"),
            (std::vector<std::string>{"segment,t_us,task,runs,min_us,max_us,mean_us,overruns,slips",
                                      "0,3,map_integrate,10,5,900,120.5,1,0", "0,4,gtsp,3,1000,40000,20000.25,0,2"}));
  EXPECT_EQ(linesOf(d.path() / "csv" / "text.csv"),
            (std::vector<std::string>{"segment,t_us,severity,message", "0,2,warning,\"low battery, \"\"returning\"\"\""}));
  EXPECT_EQ(linesOf(d.path() / "csv" / "error.csv"),
            (std::vector<std::string>{"segment,t_us,code,count,place", "0,5,17,2,link.rx"}));
  EXPECT_EQ(linesOf(d.path() / "csv" / "kv.csv"),
            (std::vector<std::string>{"segment,t_us,key,value", "0,6,arena,\"used=10,peak=20\""}));
  EXPECT_EQ(linesOf(d.path() / "csv" / "binary.csv"),
            (std::vector<std::string>{"segment,t_us,tag,data", "0,7,9,00abff"}));
  const auto config = linesOf(d.path() / "csv" / "config.csv");
  ASSERT_EQ(config.size(), 4u);  // the quoted text keeps its line breaks
  EXPECT_EQ(config[0], "segment,t_us,part,parts,text");
  EXPECT_EQ(config[1], "0,1,0,1,\"[log]");
  EXPECT_EQ(config[2], "flush_rate_hz = 10");
  EXPECT_EQ(config[3], "\"");
  EXPECT_EQ(linesOf(d.path() / "csv" / "unknown.csv"),
            (std::vector<std::string>{"segment,t_us,type,payload_bytes,payload_hex,reason",
                                      "0,8,999,3,010203,unknown type", "0,9,3,2,0102,malformed payload"}));
  EXPECT_EQ(linesOf(d.path() / "csv" / "headers.csv"),
            (std::vector<std::string>{"segment,offset,version,created_us,session_id,build_id",
                                      "0,0,1,42,3,gatsbi 0.1.0 test"}));
  EXPECT_EQ(linesOf(d.path() / "csv" / "damage.csv"), std::vector<std::string>{"event,offset,bytes,reason"});
  EXPECT_NE(r.summary.find("9 records read in 1 segment"), std::string::npos) << r.summary;
  EXPECT_NE(r.summary.find("task_counters 2"), std::string::npos) << r.summary;
  EXPECT_NE(r.summary.find("tail clean"), std::string::npos) << r.summary;
  EXPECT_EQ(r.summary.find('\n'), std::string::npos) << "one line";
}

TEST(GatsbiLogCsv, ExitCodesAndReasons) {
  TempDir d;
  const auto good = sampleLog();
  const fs::path clean = d.path() / "clean.log";
  writeFile(clean, good);
  std::string out;
  std::string err;
  EXPECT_EQ(runTool({clean.string(), "--csv", (d.path() / "c").string()}, &out, &err), 0) << err;
  EXPECT_NE(out.find("tail clean"), std::string::npos) << out;

  auto torn_bytes = good;
  torn_bytes.erase(torn_bytes.end() - 3, torn_bytes.end());
  const fs::path torn = d.path() / "torn.log";
  writeFile(torn, torn_bytes);
  EXPECT_EQ(runTool({torn.string(), "--csv", (d.path() / "t").string()}, &out, &err), 0) << err;
  EXPECT_NE(out.find("tail torn"), std::string::npos) << out;
  EXPECT_NE(out.find("8 records read"), std::string::npos) << out;

  auto corrupt_bytes = good;
  corrupt_bytes[good.size() / 2] ^= 0x20;
  const fs::path corrupt = d.path() / "corrupt.log";
  writeFile(corrupt, corrupt_bytes);
  EXPECT_EQ(runTool({corrupt.string(), "--csv", (d.path() / "x").string()}, &out, &err), kExitDamaged);
  EXPECT_NE(out.find("1 corrupt regions"), std::string::npos) << out;
  EXPECT_NE(err.find("corrupt at offset"), std::string::npos) << err;
  EXPECT_EQ(linesOf(d.path() / "x" / "damage.csv").size(), 2u);

  auto version_bytes = good;
  version_bytes[8] = 2;
  const fs::path version = d.path() / "v2.log";
  writeFile(version, version_bytes);
  EXPECT_EQ(runTool({version.string(), "--csv", (d.path() / "v").string()}, &out, &err), 2);
  EXPECT_NE(err.find("unsupported format version 2"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line: " << err;

  const fs::path text = d.path() / "notes.txt";
  writeFile(text, {'h', 'e', 'l', 'l', 'o'});
  EXPECT_EQ(runTool({text.string(), "--csv", (d.path() / "n").string()}, &out, &err), 2);
  EXPECT_NE(err.find("bad magic"), std::string::npos) << err;

  const fs::path empty = d.path() / "empty.log";
  writeFile(empty, {});
  EXPECT_EQ(runTool({empty.string(), "--csv", (d.path() / "e").string()}, &out, &err), 2);
  EXPECT_NE(err.find("empty"), std::string::npos) << err;

  EXPECT_EQ(runTool({(d.path() / "missing.log").string(), "--csv", (d.path() / "m").string()}, &out, &err), 2);
  EXPECT_NE(err.find("cannot open"), std::string::npos) << err;
  EXPECT_EQ(runTool({}, &out, &err), 2);
  EXPECT_EQ(runTool({clean.string(), "--bogus"}, &out, &err), 2);
  EXPECT_EQ(runTool({d.path().string()}, &out, &err), 2);
}

#ifdef GATSBI_LOG_EXE
TEST(GatsbiLogCsv, TheProgramRunsFromTheBuildTree) {
  TempDir d;
  const fs::path log = d.path() / "flight.log";
  writeFile(log, sampleLog());
  const std::string cmd = std::string(GATSBI_LOG_EXE) + " " + log.string() + " --csv " + (d.path() / "csv").string() +
                          " > " + (d.path() / "out.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_TRUE(fs::exists(d.path() / "csv" / "task_counters.csv"));
  const auto out = linesOf(d.path() / "out.txt");
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NE(out[0].find("9 records read"), std::string::npos) << out[0];
  EXPECT_EQ(fs::path(GATSBI_LOG_EXE).parent_path().filename(), "tools") << "the contract's build/<preset>/tools/gatsbi-log";
}
#endif

}  // namespace
}  // namespace gatsbi::tools
