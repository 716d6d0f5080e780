#include "parallel/wcds.h"

#include <algorithm>

#include "core/check.h"
#include "parallel/fields_json.h"

namespace psfm {
namespace {

enum class Color : char { kWhite, kGray, kBlack };

// State of the colouring; vertices of other components are never touched.
struct Coloring {
  const MatchGraph& graph;
  std::vector<Color> color;
  std::vector<int> white_neighbors;       // N_ngb per vertex
  std::vector<double> best_black_weight;  // w_ij: largest edge weight to a black vertex
  std::vector<int> gray;                  // gray vertices, unordered
  size_t num_white = 0;                   // white vertices in the current component

  explicit Coloring(const MatchGraph& g)
      : graph(g), color(g.NumVertices(), Color::kWhite), white_neighbors(g.NumVertices(), 0),
        best_black_weight(g.NumVertices(), 0.0) {
    for (size_t v = 0; v < g.NumVertices(); ++v) white_neighbors[v] = static_cast<int>(g.adjacency[v].size());
  }

  void LeaveWhite(int v) {
    --num_white;
    for (const auto& [u, e] : graph.adjacency[v]) --white_neighbors[u];
  }

  // Step 2: scan v (black) and mark its white neighbours gray.
  void Scan(int v) {
    if (color[v] == Color::kWhite) LeaveWhite(v);
    if (color[v] == Color::kGray) gray.erase(std::find(gray.begin(), gray.end(), v));
    color[v] = Color::kBlack;
    for (const auto& [u, e] : graph.adjacency[v]) {
      if (color[u] == Color::kWhite) {
        LeaveWhite(u);
        color[u] = Color::kGray;
        gray.push_back(u);
      }
      if (color[u] == Color::kGray) best_black_weight[u] = std::max(best_black_weight[u], graph.edges[e].weight);
    }
  }
};

// Step 1 + the loop of steps 2-3 on one component; returns the black vertices in scan order.
std::vector<int> ComponentWcds(const std::vector<int>& component, const WcdsOptions& options,
                               int max_white_neighbors, Coloring* state) {
  const double r_vw = options.vertex_weight_ratio;
  int start = component.front();
  for (int v : component) {
    if (state->white_neighbors[v] > state->white_neighbors[start]) start = v;  // ascending: ties keep the lowest
  }
  state->num_white = component.size();
  std::vector<int> black;
  int current = start;
  for (;;) {
    state->Scan(current);
    black.push_back(current);
    if (state->num_white == 0) break;
    PSFM_CHECK_MSG(!state->gray.empty(), "white vertices left but no gray vertex: component not connected");
    int best = -1;
    double best_importance = -1;
    for (int g : state->gray) {
      if (options.only_extending_vertices && state->white_neighbors[g] == 0) continue;
      const double w_ngb = max_white_neighbors > 0
                               ? static_cast<double>(state->white_neighbors[g]) / max_white_neighbors
                               : 0.0;                                                    // Eq. 6
      const double importance = r_vw * w_ngb + (1 - r_vw) * state->best_black_weight[g];  // Eq. 5
      if (importance > best_importance || (importance == best_importance && g < best)) {
        best_importance = importance;
        best = g;
      }
    }
    PSFM_CHECK_MSG(best >= 0, "white vertices left but no gray vertex with a white neighbour");
    current = best;
  }
  state->gray.clear();  // gray vertices of this component stay gray (dominated)
  return black;
}

}  // namespace

void WcdsOptions::Check() const {
  if (!(vertex_weight_ratio >= 0 && vertex_weight_ratio <= 1)) {
    throw InputError("WcdsOptions.vertex_weight_ratio must be in [0, 1]");
  }
}

WcdsResult ExtractWcds(const MatchGraph& graph, const WcdsOptions& options) {
  options.Check();
  WcdsResult result;
  for (const auto& list : graph.adjacency) {
    result.max_white_neighbors = std::max(result.max_white_neighbors, static_cast<int>(list.size()));
  }
  Coloring state(graph);
  for (std::vector<int>& component : ConnectedComponents(graph)) {
    WcdsComponent c;
    c.black = ComponentWcds(component, options, result.max_white_neighbors, &state);
    c.vertices = std::move(component);
    result.vertices.insert(result.vertices.end(), c.black.begin(), c.black.end());
    result.components.push_back(std::move(c));
  }
  std::sort(result.vertices.begin(), result.vertices.end());
  for (int v : result.vertices) result.image_ids.push_back(graph.vertices[v].image_id);
  result.selected_ratio =
      graph.NumVertices() > 0 ? static_cast<double>(result.vertices.size()) / graph.NumVertices() : 0.0;
  return result;
}

bool IsConnectedDominatingSet(const MatchGraph& graph, const std::vector<int>& component,
                              const std::vector<int>& set) {
  if (set.empty()) return component.empty();
  if (ConnectedComponents(graph, set).size() != 1) return false;
  std::vector<char> in_set(graph.NumVertices(), 0);
  for (int v : set) in_set[v] = 1;
  for (int v : component) {
    if (in_set[v]) continue;
    bool dominated = false;
    for (const auto& [u, e] : graph.adjacency[v]) dominated = dominated || in_set[u];
    if (!dominated) return false;
  }
  return true;
}

std::vector<int> GreedyDominatingSet(const MatchGraph& graph) {
  const size_t n = graph.NumVertices();
  std::vector<char> dominated(n, 0), chosen(n, 0);
  std::vector<int> gain(n);  // undominated vertices in the closed neighbourhood
  for (size_t v = 0; v < n; ++v) gain[v] = static_cast<int>(graph.adjacency[v].size()) + 1;
  size_t remaining = n;
  std::vector<int> set;
  auto dominate = [&](int u) {
    if (dominated[u]) return;
    dominated[u] = 1;
    --remaining;
    --gain[u];
    for (const auto& [w, e] : graph.adjacency[u]) --gain[w];
  };
  while (remaining > 0) {
    int best = -1;
    for (size_t v = 0; v < n; ++v)
      if (!chosen[v] && (best < 0 || gain[v] > gain[best])) best = static_cast<int>(v);
    chosen[best] = 1;
    set.push_back(best);
    dominate(best);
    for (const auto& [u, e] : graph.adjacency[best]) dominate(u);
  }
  std::sort(set.begin(), set.end());
  return set;
}

nlohmann::json WcdsToJson(const MatchGraph& graph, const WcdsResult& result, const WcdsOptions& options) {
  nlohmann::json j = FieldToJson(options);
  j["greedy_dominating_set_size"] = GreedyDominatingSet(graph).size();
  j["num_images"] = graph.NumVertices();
  j["num_selected"] = result.vertices.size();
  j["selected_ratio"] = result.selected_ratio;
  j["max_white_neighbors"] = result.max_white_neighbors;
  j["image_ids"] = result.image_ids;
  j["components"] = nlohmann::json::array();
  for (const WcdsComponent& c : result.components) {
    nlohmann::json order = nlohmann::json::array();
    for (int v : c.black) order.push_back(graph.vertices[v].image_id);
    j["components"].push_back({{"num_images", c.vertices.size()}, {"selection_order", order}});
  }
  return j;
}

}  // namespace psfm
