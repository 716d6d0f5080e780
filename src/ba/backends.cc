// The table of bundle-adjustment backends (BundleAdjustmentOptions::backend). A new solver:
// implement BundleAdjuster (problem = BundleAdjustmentConfig + Reconstruction) in its own file
// and add one line here.
#include <string>
#include <vector>

#include "ba/bundle_adjustment.h"
#include "core/check.h"

namespace psfm {
namespace {

struct BundleAdjusterBackend {
  const char* name;
  std::unique_ptr<BundleAdjuster> (*make)(const BundleAdjustmentOptions& options);
};

constexpr BundleAdjusterBackend kBackends[] = {
    {"ceres", MakeCeresBundleAdjuster},
    {"ceres_iterative", MakeCeresIterativeBundleAdjuster},
};

}  // namespace

std::unique_ptr<BundleAdjuster> MakeBundleAdjuster(const BundleAdjustmentOptions& options) {
  for (const BundleAdjusterBackend& b : kBackends)
    if (options.backend == b.name) return b.make(options);
  throw InputError("BundleAdjustmentOptions.backend '" + options.backend + "' is not a BA backend");
}

std::vector<std::string> BundleAdjusterBackendNames() {
  std::vector<std::string> names;
  for (const BundleAdjusterBackend& b : kBackends) names.push_back(b.name);
  return names;
}

}  // namespace psfm
