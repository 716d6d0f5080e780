#include "parallel/job_plan.h"

#include <algorithm>

namespace psfm {

JobPlan PlanJobImages(const MatchGraph& graph, const WcdsResult& wcds, const ClusteringResult& clusters,
                      size_t min_global_images) {
  JobPlan plan;
  auto isolated = [&](int v) { return graph.adjacency[v].empty(); };
  std::vector<char> in_global(graph.NumVertices(), 0);
  size_t global_size = 0;
  for (int v : wcds.vertices)
    if (!isolated(v)) in_global[v] = 1, ++global_size;
  // Prim's growth by the strongest edge leaving the set; O(n * edges), run once per plan on
  // small global models only.
  while (global_size > 0 && global_size < min_global_images) {
    int best = -1;
    double best_weight = -1;
    for (size_t v = 0; v < graph.NumVertices(); ++v) {
      if (!in_global[v]) continue;
      for (const auto& [u, e] : graph.adjacency[v]) {
        const double w = graph.edges[e].weight;
        if (!in_global[u] && (w > best_weight || (w == best_weight && u < best))) best = u, best_weight = w;
      }
    }
    if (best < 0) break;  // the global model's components are exhausted
    in_global[best] = 1;
    ++global_size;
    ++plan.num_wcds_extension;
  }
  for (size_t v = 0; v < graph.NumVertices(); ++v)
    if (in_global[v]) plan.wcds_images.push_back(graph.vertices[v].image_id);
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
