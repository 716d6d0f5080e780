#include "parallel/job_plan.h"

#include <algorithm>

namespace psfm {

JobPlan PlanJobImages(const MatchGraph& graph, const WcdsResult& wcds, const ClusteringResult& clusters) {
  JobPlan plan;
  auto isolated = [&](int v) { return graph.adjacency[v].empty(); };
  for (int v : wcds.vertices)
    if (!isolated(v)) plan.wcds_images.push_back(graph.vertices[v].image_id);
  for (const std::vector<int>& cluster : clusters.clusters) {
    std::vector<image_t> ids;
    for (int v : cluster)
      if (!isolated(v)) ids.push_back(graph.vertices[v].image_id);
    if (!ids.empty()) plan.clusters.push_back(std::move(ids));
  }
  for (size_t v = 0; v < graph.NumVertices(); ++v)
    if (isolated(static_cast<int>(v))) plan.resection_only.push_back(graph.vertices[v].image_id);
  std::sort(plan.wcds_images.begin(), plan.wcds_images.end());
  std::sort(plan.resection_only.begin(), plan.resection_only.end());
  return plan;
}

}  // namespace psfm
