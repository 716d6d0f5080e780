// Candidate pairs of guided matching, see guided_candidates.h.
#include "features/guided_candidates.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "core/check.h"
#include "features/guided_matching.h"

namespace psfm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Line l / |l_xy| (so that l . (x, y, 1) is a signed distance in pixels), or zero if degenerate.
Eigen::Vector3d NormalizedLine(const Eigen::Vector3d& l) {
  const double n = std::hypot(l.x(), l.y());
  return n > 0 ? Eigen::Vector3d(l / n) : Eigen::Vector3d::Zero();
}

// Angle in [0, pi) of a direction (lines are undirected).
double LineAngle(double dx, double dy) {
  double a = std::atan2(dy, dx);
  if (a < 0) a += kPi;
  if (a >= kPi) a -= kPi;
  return a;
}

// The exact two-sided test of a pair, on the per-feature lines (F) or transfers (H).
struct PairTest {
  bool use_homography = false;
  double t = 0;
  const std::vector<Eigen::Vector2d>* points1 = nullptr;
  const std::vector<Eigen::Vector2d>* points2 = nullptr;
  std::vector<Eigen::Vector3d> forward;  // per feature of image 1: line F x1, or H x1 (z = 1)
  std::vector<char> has_forward;         // the line (transfer) is defined
  std::vector<Eigen::Vector3d> back;     // per feature of image 2: line F^T x2, or H^-1 x2 (z = 1, or 0: none)

  PairTest(const std::vector<Eigen::Vector2d>& p1, const std::vector<Eigen::Vector2d>& p2,
           const GuidedGeometry& geometry, double max_error_px)
      : use_homography(geometry.use_homography), t(max_error_px), points1(&p1), points2(&p2) {
    forward.resize(p1.size());
    has_forward.assign(p1.size(), 0);
    back.resize(p2.size());
    const Eigen::Matrix3d H_inverse = use_homography ? Eigen::Matrix3d(geometry.H.inverse()) : Eigen::Matrix3d::Zero();
    for (size_t j = 0; j < p2.size(); ++j) {
      if (!use_homography) {
        back[j] = NormalizedLine(geometry.F.transpose() * p2[j].homogeneous());
      } else {
        const Eigen::Vector3d q = H_inverse * p2[j].homogeneous();
        back[j] = q.z() != 0 ? Eigen::Vector3d(q.x() / q.z(), q.y() / q.z(), 1) : Eigen::Vector3d::Zero();
      }
    }
    for (size_t i = 0; i < p1.size(); ++i) {
      if (!p1[i].allFinite()) continue;
      if (use_homography) {
        const Eigen::Vector3d p = geometry.H * p1[i].homogeneous();
        if (p.z() == 0) continue;
        forward[i] = Eigen::Vector3d(p.x() / p.z(), p.y() / p.z(), 1);
        has_forward[i] = forward[i].allFinite();
      } else {
        forward[i] = NormalizedLine(geometry.F * p1[i].homogeneous());
        has_forward[i] = !forward[i].head<2>().isZero() && forward[i].allFinite();
      }
    }
  }

  bool Accept(int i, int j) const {
    const Eigen::Vector2d& x1 = (*points1)[static_cast<size_t>(i)];
    const Eigen::Vector2d& x2 = (*points2)[static_cast<size_t>(j)];
    const Eigen::Vector3d& f = forward[static_cast<size_t>(i)];
    const Eigen::Vector3d& b = back[static_cast<size_t>(j)];
    if (!x2.allFinite()) return false;
    if (use_homography) return b.z() != 0 && (f.head<2>() - x2).norm() <= t && (b.head<2>() - x1).norm() <= t;
    return std::abs(f.dot(x2.homogeneous())) <= t && std::abs(b.dot(x1.homogeneous())) <= t;
  }
};

// Points sorted by a key, swept by queries in increasing key order: Sweep(lo, hi) returns the
// [begin, end) range of entries with key in [lo, hi]; lo and hi must not decrease between calls.
class SortedSweep {
 public:
  void Add(double key, int index) { entries_.push_back({key, index}); }
  void Sort() { std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) { return a.key < b.key; }); }
  size_t size() const { return entries_.size(); }
  template <typename Visit>
  void Sweep(double lo, double hi, const Visit& visit) {
    while (begin_ < entries_.size() && entries_[begin_].key < lo) ++begin_;
    if (end_ < begin_) end_ = begin_;
    while (end_ < entries_.size() && entries_[end_].key <= hi) ++end_;
    for (size_t k = begin_; k < end_; ++k) visit(entries_[k].index);
  }
  template <typename Visit>
  void VisitAll(const Visit& visit) const {
    for (const Entry& e : entries_) visit(e.index);
  }

 private:
  struct Entry {
    double key;
    int index;
  };
  std::vector<Entry> entries_;
  size_t begin_ = 0, end_ = 0;
};

// Appends (i, j) for every accepted j proposed by `propose(i, visit)`, queries in `order`.
template <typename Propose>
void Collect(const PairTest& test, const std::vector<int>& order, const Propose& propose,
             std::vector<std::pair<int, int>>* out) {
  for (int i : order)
    propose(i, [&](int j) {
      if (test.Accept(i, j)) out->emplace_back(i, j);
    });
}

// Queries (features with a defined line) sorted by key.
std::vector<int> SortedQueries(const PairTest& test, const std::vector<double>& key) {
  std::vector<int> order;
  for (size_t i = 0; i < test.has_forward.size(); ++i)
    if (test.has_forward[i]) order.push_back(static_cast<int>(i));
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return key[static_cast<size_t>(a)] < key[static_cast<size_t>(b)]; });
  return order;
}

void FundamentalCandidates(const PairTest& test, const Eigen::Matrix3d& F, std::vector<std::pair<int, int>>* out) {
  const std::vector<Eigen::Vector2d>& points2 = *test.points2;
  const size_t n1 = test.forward.size();
  double max_x = 0, max_c = 0;
  for (const Eigen::Vector2d& x : points2)
    if (x.allFinite()) max_x = std::max(max_x, x.norm());
  for (size_t i = 0; i < n1; ++i)
    if (test.has_forward[i]) max_c = std::max(max_c, std::abs(test.forward[i].z()));
  // Epipole of image 2: the left null vector of F (every line F x1 passes through it if F has rank 2).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(F, Eigen::ComputeFullU);
  const Eigen::Vector3d e = svd.matrixU().col(2);

  // Parallel sweep: lines ~ perpendicular to m, the normal of the lines through the epipole's
  // direction; |l . x| <= t implies |m . x + c'| <= t + |l_xy - m| |x| (l's sign flipped to m's side).
  const Eigen::Vector2d d = e.head<2>().norm() > 0 ? Eigen::Vector2d(e.head<2>().normalized()) : Eigen::Vector2d(1, 0);
  const Eigen::Vector2d m(-d.y(), d.x());
  double max_deviation = 0;
  std::vector<double> offset(n1, 0.0);  // -c' of each line: the m . x value of its points
  for (size_t i = 0; i < n1; ++i) {
    if (!test.has_forward[i]) continue;
    const Eigen::Vector3d& l = test.forward[i];
    const double sign = l.head<2>().dot(m) >= 0 ? 1.0 : -1.0;
    max_deviation = std::max(max_deviation, (sign * l.head<2>() - m).norm());
    offset[i] = -sign * l.z();
  }
  const double margin = 1e-9 * (1 + max_x + max_c);
  const double t_parallel = test.t + max_deviation * max_x + margin;

  // Pencil sweep about a finite epipole E: |l . x| <= t implies r |sin(phi - theta)| <= t + |l . E|.
  const bool finite_epipole = e.z() != 0 && (e.head<2>() / e.z()).allFinite();
  if (t_parallel <= 1.5 * test.t || !finite_epipole) {
    SortedSweep sweep;
    for (size_t j = 0; j < points2.size(); ++j)
      if (points2[j].allFinite()) sweep.Add(m.dot(points2[j]), static_cast<int>(j));
    sweep.Sort();
    Collect(test, SortedQueries(test, offset), [&](int i, const auto& visit) {
      sweep.Sweep(offset[static_cast<size_t>(i)] - t_parallel, offset[static_cast<size_t>(i)] + t_parallel, visit);
    }, out);
    return;
  }
  const Eigen::Vector2d E = e.head<2>() / e.z();
  double max_defect = 0;
  std::vector<double> theta(n1, 0.0);
  for (size_t i = 0; i < n1; ++i) {
    if (!test.has_forward[i]) continue;
    const Eigen::Vector3d& l = test.forward[i];
    max_defect = std::max(max_defect, std::abs(l.dot(E.homogeneous())));
    theta[i] = LineAngle(-l.y(), l.x());
  }
  const double t_pencil = test.t + max_defect + 1e-9 * (1 + max_x + max_c + E.norm());
  // Rings of radius [R0 2^(k-1), R0 2^k) about E (ring 0: r < R0), angles in [0, pi) tripled
  // (phi, phi + pi, phi + 2 pi) so that a window about theta + pi never wraps.
  const double r0 = 2 * t_pencil;
  struct Ring {
    SortedSweep sweep;
    double min_radius = std::numeric_limits<double>::infinity();
  };
  std::vector<Ring> rings;
  for (size_t j = 0; j < points2.size(); ++j) {
    if (!points2[j].allFinite()) continue;
    const Eigen::Vector2d v = points2[j] - E;
    const double r = v.norm();
    const size_t k = r < r0 ? 0 : 1 + static_cast<size_t>(std::floor(std::log2(r / r0)));
    if (k >= rings.size()) rings.resize(k + 1);
    const double phi = LineAngle(v.x(), v.y());
    for (int copy = 0; copy < 3; ++copy) rings[k].sweep.Add(phi + copy * kPi, static_cast<int>(j));
    rings[k].min_radius = std::min(rings[k].min_radius, r);
  }
  rings.erase(std::remove_if(rings.begin(), rings.end(), [](const Ring& ring) { return ring.sweep.size() == 0; }),
              rings.end());
  // Half-width of each ring's angular window; a ring too close to E for a window (every angle
  // within reach) is visited whole, each point once.
  std::vector<double> window;
  std::vector<std::vector<int>> whole(rings.size());
  for (size_t k = 0; k < rings.size(); ++k) {
    rings[k].sweep.Sort();
    const double w = rings[k].min_radius > t_pencil ? std::asin(t_pencil / rings[k].min_radius) + 1e-12 : -1;
    window.push_back(w >= 1.5 ? -1 : w);
    if (window[k] >= 0) continue;
    rings[k].sweep.VisitAll([&](int j) { whole[k].push_back(j); });
    std::sort(whole[k].begin(), whole[k].end());
    whole[k].erase(std::unique(whole[k].begin(), whole[k].end()), whole[k].end());
  }
  Collect(test, SortedQueries(test, theta), [&](int i, const auto& visit) {
    const double center = theta[static_cast<size_t>(i)] + kPi;
    for (size_t k = 0; k < rings.size(); ++k) {
      if (window[k] < 0) {
        for (int j : whole[k]) visit(j);
      } else {
        rings[k].sweep.Sweep(center - window[k], center + window[k], visit);
      }
    }
  }, out);
}

void HomographyCandidates(const PairTest& test, std::vector<std::pair<int, int>>* out) {
  // Uniform grid over image 2, cells of 4 t; a transfer's box [p - t, p + t] meets <= 2 x 2 cells.
  const std::vector<Eigen::Vector2d>& points2 = *test.points2;
  Eigen::Vector2d lo(0, 0), hi(0, 0);
  bool any = false;
  for (const Eigen::Vector2d& x : points2) {
    if (!x.allFinite()) continue;
    lo = any ? lo.cwiseMin(x) : x;
    hi = any ? hi.cwiseMax(x) : x;
    any = true;
  }
  if (!any) return;
  double cell = std::max(1.0, 4 * test.t);
  const double area_cells = ((hi - lo).x() / cell + 1) * ((hi - lo).y() / cell + 1);
  const double max_cells = 4.0 * static_cast<double>(points2.size()) + 1024;
  if (area_cells > max_cells) cell *= std::sqrt(area_cells / max_cells);
  const int nx = static_cast<int>((hi - lo).x() / cell) + 1, ny = static_cast<int>((hi - lo).y() / cell) + 1;
  const auto cell_x = [&](double x) { return std::clamp(static_cast<int>(std::floor((x - lo.x()) / cell)), 0, nx - 1); };
  const auto cell_y = [&](double y) { return std::clamp(static_cast<int>(std::floor((y - lo.y()) / cell)), 0, ny - 1); };
  std::vector<int> start(static_cast<size_t>(nx) * ny + 1, 0), cell_of(points2.size(), -1);
  for (size_t j = 0; j < points2.size(); ++j) {
    if (!points2[j].allFinite()) continue;
    cell_of[j] = cell_y(points2[j].y()) * nx + cell_x(points2[j].x());
    ++start[static_cast<size_t>(cell_of[j]) + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<int> fill(start.begin(), start.end() - 1), members(static_cast<size_t>(start.back()));
  for (size_t j = 0; j < points2.size(); ++j)
    if (cell_of[j] >= 0) members[static_cast<size_t>(fill[static_cast<size_t>(cell_of[j])]++)] = static_cast<int>(j);
  for (size_t i = 0; i < test.forward.size(); ++i) {
    if (!test.has_forward[i]) continue;
    const Eigen::Vector3d& p = test.forward[i];
    const double r = test.t + 1e-9 * (1 + p.head<2>().norm());
    if (p.x() + r < lo.x() || p.x() - r > hi.x() || p.y() + r < lo.y() || p.y() - r > hi.y()) continue;
    for (int cy = cell_y(p.y() - r); cy <= cell_y(p.y() + r); ++cy)
      for (int cx = cell_x(p.x() - r); cx <= cell_x(p.x() + r); ++cx) {
        const size_t c = static_cast<size_t>(cy) * nx + cx;
        for (int k = start[c]; k < start[c + 1]; ++k) {
          const int j = members[static_cast<size_t>(k)];
          if (test.Accept(static_cast<int>(i), j)) out->emplace_back(static_cast<int>(i), j);
        }
      }
  }
}

bool UsableGeometry(const GuidedGeometry& geometry) {
  if (geometry.use_homography) return geometry.H.allFinite() && std::abs(geometry.H.determinant()) >= 1e-12;
  return geometry.F.allFinite() && !geometry.F.isZero();
}

// The checks and the pair test both entry points share; `fill` appends the candidates.
template <typename Fill>
std::vector<std::pair<int, int>> CandidatesWith(const std::vector<Eigen::Vector2d>& points1,
                                                const std::vector<Eigen::Vector2d>& points2,
                                                const GuidedGeometry& geometry, double max_error_px, Fill fill) {
  PSFM_CHECK(max_error_px > 0);
  std::vector<std::pair<int, int>> out;
  if (points1.empty() || points2.empty() || !UsableGeometry(geometry)) return out;
  const PairTest test(points1, points2, geometry, max_error_px);
  fill(test, &out);
  return out;
}

}  // namespace

std::vector<std::pair<int, int>> GuidedCandidates(const std::vector<Eigen::Vector2d>& points1,
                                                  const std::vector<Eigen::Vector2d>& points2,
                                                  const GuidedGeometry& geometry, double max_error_px) {
  return CandidatesWith(points1, points2, geometry, max_error_px,
                        [&](const PairTest& test, std::vector<std::pair<int, int>>* out) {
                          out->reserve(16 * points1.size());  // a few dozen candidates per feature on real images
                          if (geometry.use_homography) HomographyCandidates(test, out);
                          else FundamentalCandidates(test, geometry.F, out);
                        });
}

std::vector<std::pair<int, int>> GuidedCandidatesNaive(const std::vector<Eigen::Vector2d>& points1,
                                                       const std::vector<Eigen::Vector2d>& points2,
                                                       const GuidedGeometry& geometry, double max_error_px) {
  return CandidatesWith(points1, points2, geometry, max_error_px,
                        [&](const PairTest& test, std::vector<std::pair<int, int>>* out) {
                          for (size_t i = 0; i < points1.size(); ++i) {
                            if (!test.has_forward[i]) continue;
                            for (size_t j = 0; j < points2.size(); ++j)
                              if (test.Accept(static_cast<int>(i), static_cast<int>(j)))
                                out->emplace_back(static_cast<int>(i), static_cast<int>(j));
                          }
                        });
}

}  // namespace psfm
