// Weighted match graph ("TCN", paper section III-B): vertices are images, edges are verified
// pairs with at least `min_num_inliers` inliers, weighted by Eq. 2-4:
//   w_ij      = R_ew * w_inlier + (1 - R_ew) * w_overlap                   (Eq. 2)
//   w_inlier  = log(N_inlier) / log(N_max_inlier)                          (Eq. 3)
//   w_overlap = (CH_i + CH_j) / (A_i + A_j)                                (Eq. 4)
// CH_i is the area of the convex hull of the pair's inlier keypoints in image i (px^2) and A_i
// the image area (px^2); N_max_inlier is the largest inlier count over the kept pairs.
// Vertices are addressed by index (0..n-1); vertices[v].image_id maps back to the database.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/fields.h"
#include "core/progress.h"
#include "core/types.h"
#include "features/database.h"

namespace psfm {

struct MatchGraphOptions {
  int min_num_inliers = 50;        // pairs with fewer verified inliers are dropped, >= 1
  double edge_weight_ratio = 0.5;  // R_ew of Eq. 2, in [0, 1]
  int num_threads = -1;            // hull computation threads when loading; <= 0 means all cores
  void Check() const;              // throws InputError naming the bad field
};

// The field list (core/fields.h): the CLI flags (tools/field_flags.h), round-trip test.
PSFM_VISIT_FIELDS(MatchGraphOptions) {
  PSFM_FIELD(min_num_inliers);
  PSFM_FIELD(edge_weight_ratio);
  PSFM_FIELD(num_threads);
}

struct MatchGraphVertex {
  image_t image_id = kInvalidImageId;
  std::string name;
};

// What the weight of one verified pair is computed from.
struct PairOverlap {
  image_t image_id1 = kInvalidImageId;
  image_t image_id2 = kInvalidImageId;
  int num_inliers = 0;
  double hull_area1_px2 = 0;   // CH_i: convex hull of the inlier keypoints in image 1
  double hull_area2_px2 = 0;   // CH_j
  double image_area1_px2 = 0;  // A_i = width * height of image 1
  double image_area2_px2 = 0;  // A_j
};

struct MatchGraphEdge {
  int v1 = -1, v2 = -1;    // vertex indices, v1 < v2
  int num_inliers = 0;
  double w_inlier = 0;     // Eq. 3
  double w_overlap = 0;    // Eq. 4
  double weight = 0;       // Eq. 2
};

struct MatchGraph {
  std::vector<MatchGraphVertex> vertices;  // sorted by image id
  std::vector<MatchGraphEdge> edges;       // sorted by (v1, v2)
  // adjacency[v]: (neighbour vertex, edge index), sorted by neighbour.
  std::vector<std::vector<std::pair<int, int>>> adjacency;
  int max_num_inliers = 0;  // N_max_inlier over the kept edges

  size_t NumVertices() const { return vertices.size(); }
  // Index of the vertex of an image, -1 when absent (binary search).
  int VertexOf(image_t image_id) const;
  // Sum of the weights of the edges at v.
  double WeightedDegree(int v) const;
};

// Builds the graph from plain inputs (pure). Pairs below the inlier limit or touching an image
// that is not in `vertices` are dropped; duplicate pairs are an error (PSFM_CHECK).
MatchGraph BuildMatchGraph(std::vector<MatchGraphVertex> vertices, const std::vector<PairOverlap>& pairs,
                           const MatchGraphOptions& options);

// A graph given directly by weighted edges (v1 != v2 vertex indices; weights taken as given;
// vertex i gets image id i + 1). For tests and for callers with their own weights.
MatchGraph MakeGraphFromEdges(int num_vertices, const std::vector<std::pair<std::pair<int, int>, double>>& edges);

// Connected components (vertex indices sorted ascending), largest first, ties by smallest vertex.
std::vector<std::vector<int>> ConnectedComponents(const MatchGraph& graph);
// Same, for the subgraph induced by `subset` (vertex indices of `graph`).
std::vector<std::vector<int>> ConnectedComponents(const MatchGraph& graph, const std::vector<int>& subset);

// Reads every verified pair of the database, computes the hull areas of its inlier keypoints
// (geometry/convex_hull.h) and builds the graph over all images of the database.
MatchGraph LoadMatchGraph(const Database& database, const MatchGraphOptions& options,
                          const ProgressCallback& progress = {});

// {"vertices": [{"index", "image_id", "name"}], "edges": [{"i", "j", "image_id1", "image_id2",
//  "inliers", "w_inlier", "w_overlap", "weight"}], "components": [[image ids]], "max_inliers"}
nlohmann::json MatchGraphToJson(const MatchGraph& graph);
// GraphML (yEd, Gephi, networkx read it): node ids = image ids, attributes name/inliers/weight.
std::string MatchGraphToGraphML(const MatchGraph& graph);

}  // namespace psfm
