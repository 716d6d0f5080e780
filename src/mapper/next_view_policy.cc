#include "mapper/next_view_policy.h"

#include "mapper/spread_score.h"

namespace psfm {

double NextImageScore(const MapperState& s, image_t image_id) {
  const Image& image = s.rec.images.at(image_id);
  std::vector<Eigen::Vector2d> visible;
  const size_t offset = s.graph->FeatureIndex(image_id, 0);
  for (size_t k = 0; k < image.points2D.size(); ++k)
    if (s.num_tri_corrs[offset + k] > 0) visible.push_back(image.points2D[k].xy);
  return visible.size() * SpreadScore(s.rec.cameras.at(image.camera_id), visible, 6);
}

namespace {

// "visible_count": the number of features whose matches have a 3D point (the paper's rule).
double VisibleCountScore(const MapperState& s, image_t image_id) {
  return s.num_visible[s.graph->ImageIndex(image_id)];
}

struct NextViewPolicy {
  const char* name;
  NextViewScore score;
};

// The policies: one line each.
constexpr NextViewPolicy kPolicies[] = {
    {"visible_x_spread", NextImageScore},
    {"visible_count", VisibleCountScore},
};

}  // namespace

NextViewScore FindNextViewPolicy(const std::string& name) {
  for (const NextViewPolicy& p : kPolicies)
    if (name == p.name) return p.score;
  return nullptr;
}

std::vector<std::string> NextViewPolicyNames() {
  std::vector<std::string> names;
  for (const NextViewPolicy& p : kPolicies) names.push_back(p.name);
  return names;
}

}  // namespace psfm
