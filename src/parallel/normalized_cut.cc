#include "parallel/normalized_cut.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymEigsSolver.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {

constexpr double kMinDegree = 1e-12;     // guards D^-1/2 against zero-weight vertices
constexpr int kDenseFallbackMax = 2000;  // largest subgraph solved densely when Lanczos fails
constexpr uint64_t kStartVectorSeed = 20240607;

// The induced subgraph in local indices 0..n-1.
struct LocalGraph {
  std::vector<int> vertices;                     // local -> graph vertex (ascending)
  std::vector<std::vector<std::pair<int, double>>> adjacency;  // local neighbours and weights
  std::vector<double> degree;                    // d_i = sum_j w_ij
};

LocalGraph MakeLocal(const MatchGraph& graph, const std::vector<int>& subset) {
  LocalGraph local;
  local.vertices = subset;
  std::sort(local.vertices.begin(), local.vertices.end());
  std::vector<int> local_of(graph.NumVertices(), -1);
  for (size_t i = 0; i < local.vertices.size(); ++i) local_of[local.vertices[i]] = static_cast<int>(i);
  local.adjacency.resize(local.vertices.size());
  local.degree.assign(local.vertices.size(), 0.0);
  for (size_t i = 0; i < local.vertices.size(); ++i) {
    for (const auto& [u, e] : graph.adjacency[local.vertices[i]]) {
      if (local_of[u] < 0) continue;
      local.adjacency[i].emplace_back(local_of[u], graph.edges[e].weight);
      local.degree[i] += graph.edges[e].weight;
    }
  }
  return local;
}

// Eigenvector of the second-largest eigenvalue of M = D^-1/2 W D^-1/2, mapped back to the
// generalized eigenvector x = D^-1/2 y of (D - W) x = lambda D x.
Eigen::VectorXd FiedlerVector(const LocalGraph& g, const NormalizedCutOptions& options, bool* fell_back) {
  const int n = static_cast<int>(g.vertices.size());
  Eigen::VectorXd inv_sqrt_d(n);
  for (int i = 0; i < n; ++i) inv_sqrt_d[i] = 1.0 / std::sqrt(std::max(g.degree[i], kMinDegree));
  std::vector<Eigen::Triplet<double>> triplets;
  for (int i = 0; i < n; ++i) {
    for (const auto& [j, w] : g.adjacency[i]) triplets.emplace_back(i, j, w * inv_sqrt_d[i] * inv_sqrt_d[j]);
  }
  Eigen::SparseMatrix<double> m(n, n);
  m.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::VectorXd y;
  *fell_back = false;
  if (n >= options.dense_max_vertices) {
    Spectra::SparseSymMatProd<double> op(m);
    const int ncv = std::min(n, std::max(20, 2 * 2 + 1));
    Spectra::SymEigsSolver<Spectra::SparseSymMatProd<double>> eigs(op, 2, ncv);
    Rng rng = MakeRng(kStartVectorSeed);
    std::uniform_real_distribution<double> u(0.5, 1.5);
    Eigen::VectorXd start(n);
    for (int i = 0; i < n; ++i) start[i] = u(rng);
    eigs.init(start.data());
    eigs.compute(Spectra::SortRule::LargestAlge, options.max_eigen_iterations, options.eigen_tolerance);
    if (eigs.info() == Spectra::CompInfo::Successful) {
      y = eigs.eigenvectors().col(1);  // columns sorted by descending eigenvalue
    } else {
      *fell_back = true;
    }
  }
  if (y.size() == 0) {
    PSFM_CHECK_MSG(n <= kDenseFallbackMax, "Lanczos did not converge on a subgraph of " << n << " vertices");
    const Eigen::MatrixXd m_dense(m);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> dense(m_dense);
    y = dense.eigenvectors().col(n - 2);  // ascending eigenvalues: n-1 is the largest (= 1)
  }
  Eigen::VectorXd x = inv_sqrt_d.cwiseProduct(y);
  // Fix the sign so the result does not depend on the solver's arbitrary choice.
  if (x[0] < 0) x = -x;
  return x;
}

// Threshold sweep over the sorted vector: the prefix A minimising Ncut(A, V \ A). Returns in_a
// per local vertex.
std::vector<char> BestSweepCut(const LocalGraph& g, const Eigen::VectorXd& x) {
  const int n = static_cast<int>(g.vertices.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return x[a] < x[b]; });
  const double total = std::accumulate(g.degree.begin(), g.degree.end(), 0.0);
  std::vector<char> in_a(n, 0);
  double cut = 0, assoc_a = 0, best = std::numeric_limits<double>::infinity();
  int best_k = 1;
  for (int k = 0; k + 1 < n; ++k) {
    const int v = order[k];
    double to_a = 0;
    for (const auto& [u, w] : g.adjacency[v]) to_a += in_a[u] ? w : 0.0;
    in_a[v] = 1;
    cut += g.degree[v] - 2 * to_a;
    assoc_a += g.degree[v];
    const double assoc_b = total - assoc_a;
    const double ncut = (assoc_a > 0 ? cut / assoc_a : 1.0) + (assoc_b > 0 ? cut / assoc_b : 1.0);
    if (ncut < best) {
      best = ncut;
      best_k = k + 1;
    }
  }
  std::fill(in_a.begin(), in_a.end(), 0);
  for (int k = 0; k < best_k; ++k) in_a[order[k]] = 1;
  return in_a;
}

// Merges clusters below the minimum size into their most strongly connected neighbour.
void MergeTinyClusters(const MatchGraph& graph, const NormalizedCutOptions& options, ClusteringResult* result) {
  const double min_size = options.min_cluster_fraction * options.cluster_size;
  auto& clusters = result->clusters;
  for (bool merged = true; merged;) {
    merged = false;
    std::vector<int> cluster_of(graph.NumVertices(), -1);
    for (size_t c = 0; c < clusters.size(); ++c) {
      for (int v : clusters[c]) cluster_of[v] = static_cast<int>(c);
    }
    std::vector<int> order(clusters.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return clusters[a].size() < clusters[b].size(); });
    for (int c : order) {
      if (static_cast<double>(clusters[c].size()) >= min_size) break;
      std::map<int, double> link;  // neighbour cluster -> total edge weight
      for (int v : clusters[c]) {
        for (const auto& [u, e] : graph.adjacency[v]) {
          if (cluster_of[u] != c) link[cluster_of[u]] += graph.edges[e].weight;
        }
      }
      int target = -1;
      double best = -1;
      for (const auto& [other, w] : link) {
        if (clusters[other].size() + clusters[c].size() > static_cast<size_t>(options.cluster_size)) continue;
        if (w > best) {
          best = w;
          target = other;
        }
      }
      if (target < 0) continue;
      clusters[target].insert(clusters[target].end(), clusters[c].begin(), clusters[c].end());
      std::sort(clusters[target].begin(), clusters[target].end());
      clusters.erase(clusters.begin() + c);
      ++result->num_merges;
      merged = true;
      break;  // indices changed: recompute
    }
  }
}

}  // namespace

void NormalizedCutOptions::Check() const {
  if (cluster_size < 1) throw InputError("NormalizedCutOptions.cluster_size must be >= 1");
  if (!(min_cluster_fraction >= 0 && min_cluster_fraction <= 1)) {
    throw InputError("NormalizedCutOptions.min_cluster_fraction must be in [0, 1]");
  }
  if (dense_max_vertices < 3) throw InputError("NormalizedCutOptions.dense_max_vertices must be >= 3");
  if (max_eigen_iterations < 1) throw InputError("NormalizedCutOptions.max_eigen_iterations must be >= 1");
  if (!(eigen_tolerance > 0)) throw InputError("NormalizedCutOptions.eigen_tolerance must be > 0");
}

double NormalizedCutValue(const MatchGraph& graph, const std::vector<int>& subset, const std::vector<char>& in_a) {
  std::vector<char> in_subset(graph.NumVertices(), 0);
  for (int v : subset) in_subset[v] = 1;
  double cut = 0, assoc_a = 0, assoc_b = 0;
  for (int v : subset) {
    for (const auto& [u, e] : graph.adjacency[v]) {
      if (!in_subset[u]) continue;
      const double w = graph.edges[e].weight;
      (in_a[v] ? assoc_a : assoc_b) += w;
      if (in_a[v] && !in_a[u]) cut += w;
    }
  }
  return (assoc_a > 0 ? cut / assoc_a : 0.0) + (assoc_b > 0 ? cut / assoc_b : 0.0);
}

ClusteringResult NormalizedCutClustering(const MatchGraph& graph, const NormalizedCutOptions& options) {
  options.Check();
  ClusteringResult result;
  std::vector<std::vector<int>> pending = ConnectedComponents(graph);
  while (!pending.empty()) {
    std::vector<int> subset = std::move(pending.back());
    pending.pop_back();
    std::vector<std::vector<int>> parts = ConnectedComponents(graph, subset);
    if (parts.size() > 1) {
      for (auto& part : parts) pending.push_back(std::move(part));
      continue;
    }
    if (subset.size() <= static_cast<size_t>(options.cluster_size)) {
      result.clusters.push_back(std::move(parts.front()));
      continue;
    }
    const LocalGraph local = MakeLocal(graph, subset);
    bool fell_back = false;
    const Eigen::VectorXd x = FiedlerVector(local, options, &fell_back);
    result.num_eigen_fallbacks += fell_back ? 1 : 0;
    const std::vector<char> in_a = BestSweepCut(local, x);
    std::vector<int> a, b;
    for (size_t i = 0; i < local.vertices.size(); ++i) (in_a[i] ? a : b).push_back(local.vertices[i]);
    ++result.num_bisections;
    pending.push_back(std::move(b));
    pending.push_back(std::move(a));
  }
  MergeTinyClusters(graph, options, &result);
  std::sort(result.clusters.begin(), result.clusters.end(),
            [](const std::vector<int>& a, const std::vector<int>& b) { return a.front() < b.front(); });
  result.cluster_of_vertex.assign(graph.NumVertices(), -1);
  for (size_t c = 0; c < result.clusters.size(); ++c) {
    for (int v : result.clusters[c]) {
      PSFM_CHECK(result.cluster_of_vertex[v] == -1);
      result.cluster_of_vertex[v] = static_cast<int>(c);
    }
  }
  return result;
}

nlohmann::json ClustersToJson(const MatchGraph& graph, const ClusteringResult& result,
                              const NormalizedCutOptions& options) {
  nlohmann::json j;
  j["cluster_size"] = options.cluster_size;
  j["num_clusters"] = result.clusters.size();
  j["num_bisections"] = result.num_bisections;
  j["clusters"] = nlohmann::json::array();
  for (size_t c = 0; c < result.clusters.size(); ++c) {
    nlohmann::json ids = nlohmann::json::array();
    for (int v : result.clusters[c]) ids.push_back(graph.vertices[v].image_id);
    j["clusters"].push_back({{"id", c}, {"size", result.clusters[c].size()}, {"image_ids", ids}});
  }
  return j;
}

}  // namespace psfm
