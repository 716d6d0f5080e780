// `psfm database --info`: what a workspace database holds (cameras, images, features, pairs).
#include <cstdio>
#include <memory>
#include <string>

#include "core/check.h"
#include "features/database.h"
#include "tools/command.h"
#include "tools/output_guard.h"

namespace psfm::cli {
namespace {

int RunDatabaseInfo(const std::string& path) {
  RequireInputFile("--database", path);
  const Database database(path, DatabaseMode::kReadOnly);
  const std::vector<ImageRecord> images = database.ReadAllImages();
  size_t num_features = 0, with_features = 0, with_gps = 0;
  for (const ImageRecord& image : images) {
    const size_t n = database.NumKeypoints(image.image_id);
    num_features += n;
    with_features += n > 0 ? 1 : 0;
    with_gps += image.HasGpsPrior() ? 1 : 0;
  }
  const auto verified = database.ReadTwoViewGeometryNumInliers();
  size_t num_inliers = 0;
  for (const auto& [pair_id, n] : verified) num_inliers += static_cast<size_t>(n);
  std::printf("database %s\n", path.c_str());
  for (const Camera& c : database.ReadAllCameras())
    std::printf("  camera %u: %dx%d fx %.2f fy %.2f cx %.2f cy %.2f%s%s\n", c.camera_id, c.width, c.height, c.fx(),
                c.fy(), c.cx(), c.cy(), c.HasDistortion() ? " distorted" : "",
                database.ReadCameraPriorFocalLength(c.camera_id) ? "" : " (default focal)");
  std::printf("  images: %zu (%zu with features, %zu with GPS prior)\n", images.size(), with_features, with_gps);
  std::printf("  features: %zu (%.0f per image)\n", num_features,
              with_features > 0 ? static_cast<double>(num_features) / with_features : 0.0);
  std::printf("  matched pairs: %zu, verified pairs: %zu, inliers: %zu (%.0f per verified pair)\n",
              database.NumMatchedPairs(), verified.size(), num_inliers,
              verified.empty() ? 0.0 : static_cast<double>(num_inliers) / verified.size());
  return 0;
}

const RegisterCommand kRegisterDatabase({"database", "Inspect a workspace database", [](CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto info = std::make_shared<bool>(false);
  app.add_option("--database", *path, "Workspace database (COLMAP schema)")->required();
  app.add_flag("--info", *info, "Print cameras and the numbers of images, features and pairs (the default)");
  return [path, info]() { return RunDatabaseInfo(*path); };
}});

}  // namespace
}  // namespace psfm::cli
