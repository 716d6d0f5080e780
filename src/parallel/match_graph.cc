#include "parallel/match_graph.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "core/check.h"
#include "core/thread_pool.h"
#include "core/xml_escape.h"
#include "geometry/convex_hull.h"

namespace psfm {
namespace {

constexpr size_t kLoadChunk = 512;  // verified pairs read per chunk (bounds memory)

void BuildAdjacency(MatchGraph* graph) {
  graph->adjacency.assign(graph->vertices.size(), {});
  for (size_t e = 0; e < graph->edges.size(); ++e) {
    const MatchGraphEdge& edge = graph->edges[e];
    graph->adjacency[edge.v1].emplace_back(edge.v2, static_cast<int>(e));
    graph->adjacency[edge.v2].emplace_back(edge.v1, static_cast<int>(e));
  }
  for (auto& list : graph->adjacency) std::sort(list.begin(), list.end());
  for (const auto& list : graph->adjacency) {
    for (size_t k = 1; k < list.size(); ++k) PSFM_CHECK_MSG(list[k - 1].first != list[k].first, "duplicate edge");
  }
}

double HullArea(const std::vector<Eigen::Vector2f>& keypoints, const std::vector<FeatureMatch>& matches,
                bool first) {
  std::vector<Eigen::Vector2d> points;
  points.reserve(matches.size());
  for (const FeatureMatch& m : matches) {
    const point2D_t idx = first ? m.idx1 : m.idx2;
    if (idx < keypoints.size()) points.push_back(keypoints[idx].cast<double>());
  }
  return PolygonArea(ConvexHull(std::move(points)));
}

}  // namespace

void MatchGraphOptions::Check() const {
  if (min_num_inliers < 1) throw InputError("MatchGraphOptions.min_num_inliers must be >= 1");
  if (!(edge_weight_ratio >= 0 && edge_weight_ratio <= 1)) {
    throw InputError("MatchGraphOptions.edge_weight_ratio must be in [0, 1]");
  }
}

int MatchGraph::VertexOf(image_t image_id) const {
  auto it = std::lower_bound(vertices.begin(), vertices.end(), image_id,
                             [](const MatchGraphVertex& v, image_t id) { return v.image_id < id; });
  return it != vertices.end() && it->image_id == image_id ? static_cast<int>(it - vertices.begin()) : -1;
}

double MatchGraph::WeightedDegree(int v) const {
  double sum = 0;
  for (const auto& [u, e] : adjacency[v]) sum += edges[e].weight;
  return sum;
}

MatchGraph BuildMatchGraph(std::vector<MatchGraphVertex> vertices, const std::vector<PairOverlap>& pairs,
                           const MatchGraphOptions& options) {
  options.Check();
  MatchGraph graph;
  std::sort(vertices.begin(), vertices.end(),
            [](const MatchGraphVertex& a, const MatchGraphVertex& b) { return a.image_id < b.image_id; });
  for (size_t i = 1; i < vertices.size(); ++i) {
    PSFM_CHECK_MSG(vertices[i - 1].image_id != vertices[i].image_id, "duplicate image " << vertices[i].image_id);
  }
  graph.vertices = std::move(vertices);
  std::vector<const PairOverlap*> kept;
  for (const PairOverlap& p : pairs) {
    if (p.num_inliers < options.min_num_inliers || p.image_id1 == p.image_id2) continue;
    if (graph.VertexOf(p.image_id1) < 0 || graph.VertexOf(p.image_id2) < 0) continue;
    kept.push_back(&p);
    graph.max_num_inliers = std::max(graph.max_num_inliers, p.num_inliers);
  }
  const double log_max = std::log(static_cast<double>(graph.max_num_inliers));
  for (const PairOverlap* p : kept) {
    MatchGraphEdge edge;
    edge.v1 = graph.VertexOf(p->image_id1);
    edge.v2 = graph.VertexOf(p->image_id2);
    if (edge.v1 > edge.v2) std::swap(edge.v1, edge.v2);
    edge.num_inliers = p->num_inliers;
    // Eq. 3; when N_max = 1 every kept pair has one inlier and log(1)/log(1) is taken as 1.
    edge.w_inlier = log_max > 0 ? std::log(static_cast<double>(p->num_inliers)) / log_max : 1.0;
    const double area = p->image_area1_px2 + p->image_area2_px2;
    edge.w_overlap = area > 0 ? (p->hull_area1_px2 + p->hull_area2_px2) / area : 0.0;  // Eq. 4
    edge.weight = options.edge_weight_ratio * edge.w_inlier + (1 - options.edge_weight_ratio) * edge.w_overlap;
    graph.edges.push_back(edge);
  }
  std::sort(graph.edges.begin(), graph.edges.end(), [](const MatchGraphEdge& a, const MatchGraphEdge& b) {
    return a.v1 != b.v1 ? a.v1 < b.v1 : a.v2 < b.v2;
  });
  BuildAdjacency(&graph);
  return graph;
}

MatchGraph MakeGraphFromEdges(int num_vertices, const std::vector<std::pair<std::pair<int, int>, double>>& edges) {
  MatchGraph graph;
  for (int v = 0; v < num_vertices; ++v) graph.vertices.push_back({static_cast<image_t>(v + 1), ""});
  for (const auto& [ij, w] : edges) {
    PSFM_CHECK(ij.first != ij.second && ij.first >= 0 && ij.second >= 0 && ij.first < num_vertices &&
               ij.second < num_vertices);
    MatchGraphEdge edge;
    edge.v1 = std::min(ij.first, ij.second);
    edge.v2 = std::max(ij.first, ij.second);
    edge.weight = w;
    graph.edges.push_back(edge);
  }
  std::sort(graph.edges.begin(), graph.edges.end(), [](const MatchGraphEdge& a, const MatchGraphEdge& b) {
    return a.v1 != b.v1 ? a.v1 < b.v1 : a.v2 < b.v2;
  });
  BuildAdjacency(&graph);
  return graph;
}

std::vector<std::vector<int>> ConnectedComponents(const MatchGraph& graph, const std::vector<int>& subset) {
  std::vector<char> in_subset(graph.NumVertices(), 0), visited(graph.NumVertices(), 0);
  for (int v : subset) in_subset[v] = 1;
  std::vector<int> sorted = subset;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::vector<int>> components;
  std::vector<int> stack;
  for (int start : sorted) {
    if (visited[start]) continue;
    components.emplace_back();
    visited[start] = 1;
    stack.push_back(start);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      components.back().push_back(v);
      for (const auto& [u, e] : graph.adjacency[v]) {
        if (in_subset[u] && !visited[u]) {
          visited[u] = 1;
          stack.push_back(u);
        }
      }
    }
    std::sort(components.back().begin(), components.back().end());
  }
  std::stable_sort(components.begin(), components.end(),
                   [](const std::vector<int>& a, const std::vector<int>& b) { return a.size() > b.size(); });
  return components;
}

std::vector<std::vector<int>> ConnectedComponents(const MatchGraph& graph) {
  std::vector<int> all(graph.NumVertices());
  for (size_t v = 0; v < all.size(); ++v) all[v] = static_cast<int>(v);
  return ConnectedComponents(graph, all);
}

MatchGraph LoadMatchGraph(const Database& database, const MatchGraphOptions& options,
                          const ProgressCallback& progress) {
  options.Check();
  std::map<camera_t, double> camera_area;
  for (const Camera& camera : database.ReadAllCameras()) {
    camera_area[camera.camera_id] = static_cast<double>(camera.width) * camera.height;
  }
  std::vector<MatchGraphVertex> vertices;
  std::map<image_t, double> image_area;
  for (const ImageRecord& image : database.ReadAllImages()) {
    vertices.push_back({image.image_id, image.name});
    auto it = camera_area.find(image.camera_id);
    image_area[image.image_id] = it != camera_area.end() ? it->second : 0.0;
  }
  std::vector<std::pair<image_pair_t, int>> counts;
  for (const auto& entry : database.ReadTwoViewGeometryNumInliers()) {
    if (entry.second >= options.min_num_inliers) counts.push_back(entry);
  }
  std::map<image_t, std::vector<Eigen::Vector2f>> keypoints;
  for (const auto& [pair_id, n] : counts) {
    const auto [a, b] = PairIdToImages(pair_id);
    for (image_t id : {a, b}) {
      if (keypoints.count(id)) continue;
      std::vector<Eigen::Vector2f>& kps = keypoints[id];
      for (const Keypoint& k : database.ReadKeypoints(id)) kps.emplace_back(k.x, k.y);
    }
  }
  std::vector<PairOverlap> overlaps(counts.size());
  for (size_t begin = 0; begin < counts.size(); begin += kLoadChunk) {
    const size_t end = std::min(counts.size(), begin + kLoadChunk);
    std::vector<std::vector<FeatureMatch>> inliers(end - begin);
    for (size_t k = begin; k < end; ++k) {
      const auto [a, b] = PairIdToImages(counts[k].first);
      std::optional<TwoViewGeometryRecord> record = database.ReadTwoViewGeometry(a, b);
      if (record) inliers[k - begin] = std::move(record->inliers);
    }
    ParallelFor(begin, end, options.num_threads, [&](size_t k) {
      const auto [a, b] = PairIdToImages(counts[k].first);
      PairOverlap& o = overlaps[k];
      o.image_id1 = a;
      o.image_id2 = b;
      o.num_inliers = static_cast<int>(inliers[k - begin].size());
      o.hull_area1_px2 = HullArea(keypoints.at(a), inliers[k - begin], true);
      o.hull_area2_px2 = HullArea(keypoints.at(b), inliers[k - begin], false);
      o.image_area1_px2 = image_area.count(a) ? image_area.at(a) : 0.0;
      o.image_area2_px2 = image_area.count(b) ? image_area.at(b) : 0.0;
    });
    ReportProgress(progress, "Match graph", end, counts.size());
  }
  return BuildMatchGraph(std::move(vertices), overlaps, options);
}

nlohmann::json MatchGraphToJson(const MatchGraph& graph) {
  nlohmann::json j;
  j["max_inliers"] = graph.max_num_inliers;
  j["vertices"] = nlohmann::json::array();
  for (size_t v = 0; v < graph.NumVertices(); ++v) {
    j["vertices"].push_back({{"index", v}, {"image_id", graph.vertices[v].image_id}, {"name", graph.vertices[v].name}});
  }
  j["edges"] = nlohmann::json::array();
  for (const MatchGraphEdge& e : graph.edges) {
    j["edges"].push_back({{"i", e.v1},
                          {"j", e.v2},
                          {"image_id1", graph.vertices[e.v1].image_id},
                          {"image_id2", graph.vertices[e.v2].image_id},
                          {"inliers", e.num_inliers},
                          {"w_inlier", e.w_inlier},
                          {"w_overlap", e.w_overlap},
                          {"weight", e.weight}});
  }
  j["components"] = nlohmann::json::array();
  for (const auto& component : ConnectedComponents(graph)) {
    nlohmann::json ids = nlohmann::json::array();
    for (int v : component) ids.push_back(graph.vertices[v].image_id);
    j["components"].push_back(ids);
  }
  return j;
}

std::string MatchGraphToGraphML(const MatchGraph& graph) {
  const auto escape = [](const std::string& text) { return EscapeXml(text); };
  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<graphml xmlns=\"http://graphml.graphdrawing.org/xmlns\">\n"
    << "  <key id=\"name\" for=\"node\" attr.name=\"name\" attr.type=\"string\"/>\n"
    << "  <key id=\"inliers\" for=\"edge\" attr.name=\"inliers\" attr.type=\"int\"/>\n"
    << "  <key id=\"weight\" for=\"edge\" attr.name=\"weight\" attr.type=\"double\"/>\n"
    << "  <graph id=\"match_graph\" edgedefault=\"undirected\">\n";
  for (const MatchGraphVertex& v : graph.vertices) {
    s << "    <node id=\"" << v.image_id << "\"><data key=\"name\">" << escape(v.name) << "</data></node>\n";
  }
  s.precision(10);
  for (const MatchGraphEdge& e : graph.edges) {
    s << "    <edge source=\"" << graph.vertices[e.v1].image_id << "\" target=\"" << graph.vertices[e.v2].image_id
      << "\"><data key=\"inliers\">" << e.num_inliers << "</data><data key=\"weight\">" << e.weight
      << "</data></edge>\n";
  }
  s << "  </graph>\n</graphml>\n";
  return s.str();
}

}  // namespace psfm
