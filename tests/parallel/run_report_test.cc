#include "parallel/run_report.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/check.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("psfm_run_report_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(WriteTextFileAtomic, WritesReplacesAndLeavesNoTemporary) {
  const fs::path dir = FreshDir("atomic");
  const fs::path file = dir / "sub" / "report.json";  // parent folders are created
  WriteTextFileAtomic(file.string(), std::string("first\0binary", 12));
  EXPECT_EQ(ReadAll(file), std::string("first\0binary", 12));
  WriteTextFileAtomic(file.string(), "second");
  EXPECT_EQ(ReadAll(file), "second");
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir / "sub")) entries += e.is_regular_file();
  EXPECT_EQ(entries, 1u);
  fs::remove_all(dir);
}

TEST(WriteTextFileAtomic, UnwritablePathIsInputErrorNamingIt) {
  const fs::path dir = FreshDir("unwritable");
  std::ofstream(dir / "plain_file") << "x";
  const std::string under_file = (dir / "plain_file" / "report.json").string();
  try {
    WriteTextFileAtomic(under_file, "text");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("plain_file"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadAll(dir / "plain_file"), "x");  // untouched
  // A folder where the file should go is not replaced.
  fs::create_directories(dir / "is_a_dir" / "keep");
  EXPECT_THROW(WriteTextFileAtomic((dir / "is_a_dir").string(), "text"), InputError);
  EXPECT_TRUE(fs::exists(dir / "is_a_dir" / "keep"));
  fs::remove_all(dir);
}

// Images 1 and 2, 1 m apart, see two points at 10 m (one observation 3 px off); image 3 is
// not registered.
Reconstruction HandMadeModel() {
  Reconstruction rec;
  rec.cameras[1] = Camera::Pinhole(1, 640, 480, 500, 500, 320, 240);
  for (image_t id : {1u, 2u, 3u}) {
    Image im;
    im.image_id = id;
    im.camera_id = 1;
    im.name = "im" + std::to_string(id) + ".jpg";
    im.registered = id != 3;  // image 3 is not registered
    im.cam_from_world.translation = Eigen::Vector3d(id == 1 ? 0.0 : -1.0, 0, 0);
    im.points2D.resize(2);
    rec.images[id] = im;
  }
  const Eigen::Vector3d pts[2] = {{0, 0, 10}, {1, 1, 10}};
  for (int k = 0; k < 2; ++k)
    for (image_t id : {1u, 2u}) {
      Image& im = rec.images[id];
      Eigen::Vector2d uv;
      ProjectToImage(rec.cameras[1], im.cam_from_world * pts[k], &uv);
      im.points2D[k].xy = uv + (k == 1 && id == 2 ? Eigen::Vector2d(3, 0) : Eigen::Vector2d::Zero());
    }
  AddPoint3D(&rec, pts[0], {{1, 0}, {2, 0}});
  AddPoint3D(&rec, pts[1], {{1, 1}, {2, 1}});
  return rec;
}

TEST(ComputeModelMetrics, HandMadeModel) {
  const Reconstruction rec = HandMadeModel();
  const ModelMetrics m = ComputeModelMetrics(rec, 5, 12.5);
  EXPECT_EQ(m.time_s, 12.5);
  EXPECT_EQ(m.num_images, 5u);
  EXPECT_EQ(m.num_registered, 2u);
  EXPECT_EQ(m.num_points3D, 2u);
  EXPECT_EQ(m.num_observations, 4u);
  EXPECT_DOUBLE_EQ(m.mean_track_length, 2.0);
  // One observation 3 px off among four: a mean of 0.75 px.
  EXPECT_NEAR(m.mean_reprojection_error_px, 0.75, 1e-9);
  // The input is not changed (the errors are computed on a copy).
  for (const auto& [id, p] : rec.points3D) EXPECT_EQ(p.error, HandMadeModel().points3D.at(id).error);

  const nlohmann::json j = MetricsToJson(m);
  EXPECT_EQ(j.at("num_registered").get<size_t>(), 2u);
  EXPECT_DOUBLE_EQ(j.at("registered_ratio").get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(j.at("mean_reprojection_error_px").get<double>(), m.mean_reprojection_error_px);
  EXPECT_EQ(j.at("num_observations").get<size_t>(), 4u);
  EXPECT_EQ(MetricsToJson(ModelMetrics{}).at("registered_ratio").get<double>(), 0.0);  // no division by 0
}

TEST(RunReportJson, StagesMergesAndMissing) {
  StageRecord s;
  s.name = "match";
  s.time_s = 3.5;
  s.cpu_s = 6.25;
  s.peak_memory_bytes = 3 * 1048576;
  s.skipped = true;
  s.summary = "12 pairs";
  const nlohmann::json js = StageToJson(s);
  EXPECT_EQ(js.at("name"), "match");
  EXPECT_EQ(js.at("time_s").get<double>(), 3.5);
  EXPECT_EQ(js.at("cpu_s").get<double>(), 6.25);
  EXPECT_EQ(js.at("peak_memory_bytes").get<size_t>(), s.peak_memory_bytes);
  EXPECT_DOUBLE_EQ(js.at("peak_memory_mb").get<double>(), 3.0);
  EXPECT_TRUE(js.at("skipped").get<bool>());
  EXPECT_EQ(js.at("summary"), "12 pairs");

  MergeReport r;
  r.success = true;
  MergeStep step;
  step.name = "cluster_002";
  step.num_common_points = 120;
  step.num_inliers = 110;
  step.ref_from_source.scale = 0.5;
  step.fuse.num_new_images = 7;
  r.merges.push_back(step);
  r.unmerged["cluster_003"] = "too few common 3D points";
  r.register_remaining.registered = {9, 4};
  r.num_common_point_queries = 6;
  const nlohmann::json jm = MergeReportToJson(r);
  ASSERT_EQ(jm.at("merges").size(), 1u);
  EXPECT_EQ(jm.at("merges")[0].at("cluster"), "cluster_002");
  EXPECT_EQ(jm.at("merges")[0].at("inliers").get<size_t>(), 110u);
  EXPECT_EQ(jm.at("merges")[0].at("scale").get<double>(), 0.5);
  EXPECT_EQ(jm.at("merges")[0].at("new_images").get<size_t>(), 7u);
  EXPECT_EQ(jm.at("unmerged").at("cluster_003"), "too few common 3D points");
  EXPECT_EQ(jm.at("resected_images").get<std::vector<image_t>>(), (std::vector<image_t>{9, 4}));
  EXPECT_EQ(jm.at("common_point_queries").get<size_t>(), 6u);

  const nlohmann::json missing = MissingToJson({{7, "no matches"}, {2, "not merged"}});
  ASSERT_EQ(missing.size(), 2u);
  EXPECT_EQ(missing[0].at("image_id").get<image_t>(), 2u);  // in id order
  EXPECT_EQ(missing[0].at("reason"), "not merged");
  EXPECT_EQ(missing[1].at("image_id").get<image_t>(), 7u);
}

}  // namespace
}  // namespace psfm
