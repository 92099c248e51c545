// gatsbi-log exports the flight log's defect records as defect.csv (host tools only).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/log/flight_log.hpp"
#include "core/vision/defects.hpp"
#include "tools/log/log_csv.hpp"

namespace gatsbi::vision {
namespace {

namespace fs = std::filesystem;

class VectorStorage final : public exec::Storage {
 public:
  exec::IoResult append(std::span<const std::uint8_t> b) override {
    bytes.insert(bytes.end(), b.begin(), b.end());
    return {exec::IoStatus::kOk, b.size()};
  }
  exec::IoStatus flush() override { return exec::IoStatus::kOk; }
  std::vector<std::uint8_t> bytes;
};

TEST(VisionDefectsCsv, DefectRecordsBecomeATable) {
  DefectEntry e;
  e.capture_index = 12;
  e.index = 0;
  e.image = "images/000012.pgm";
  e.defect.voxel = {20, 4, 8};
  e.defect.face = Face::kPosZ;
  e.defect.position_enu_m = Vec3{5.125, -1.5, 2.25};
  e.defect.confidence = 0.875f;
  e.defect.crop_box_px = BoxPx{1, 2, 30, 40};
  e.defect.range_m = 4.5;
  VectorStorage storage;
  std::vector<std::uint8_t> buffer(8192);
  log::FlightLogWriter w(storage, buffer, log::LogHeaderInfo{"test", 1, 1});
  const CropName crop = cropFileName(e.capture_index, e.index);
  ASSERT_TRUE(w.write(123, toLogRecord(e, crop.view())));
  ASSERT_EQ(w.flush(), exec::IoStatus::kOk);

  std::string dir = (fs::temp_directory_path() / "gatsbi-defect-csv-XXXXXX").string();
  ASSERT_NE(mkdtemp(dir.data()), nullptr);
  const tools::LogCsvResult r = tools::convertLogToCsv(storage.bytes, "defects.log", dir);
  ASSERT_EQ(r.exit_code, tools::kExitClean) << r.error;
  std::ifstream in(fs::path(dir) / "defect.csv");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  fs::remove_all(dir);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0],
            "segment,t_us,capture_index,index,image,box_x_min_px,box_y_min_px,box_x_max_px,box_y_max_px,confidence,"
            "voxel_i,voxel_j,voxel_k,face,x_enu_m,y_enu_m,z_enu_m,range_m,crop");
  EXPECT_EQ(lines[1], "0,123,12,0,images/000012.pgm,1,2,30,40,0.875,20,4,8,+z,5.125,-1.5,2.25,4.5,crops/000012_00.pgm");
  EXPECT_NE(r.summary.find("defect 1"), std::string::npos) << r.summary;
}

}  // namespace
}  // namespace gatsbi::vision
