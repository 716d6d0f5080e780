// Guided matching, see guided_matching.h.
#include "features/guided_matching.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/check.h"

namespace psfm {

void GuidedMatchingOptions::Check() const {
  if (!(max_error_px > 0)) throw InputError("GuidedMatchingOptions.max_error_px must be > 0");
  if (!(max_ratio > 0 && max_ratio <= 1)) throw InputError("GuidedMatchingOptions.max_ratio must be in (0, 1]");
  if (!(max_distance > 0)) throw InputError("GuidedMatchingOptions.max_distance must be > 0");
}

namespace {

// Point indices in strips across one axis (x for axis 0, y for axis 1), each strip cut into
// short bins along the other axis and stored contiguously (CSR): the points of one strip
// between two values of the other coordinate are one index range, so a band query costs one
// range per strip.
class StripIndex {
 public:
  StripIndex(const std::vector<Eigen::Vector2d>& points, int axis, double strip_width, double bin)
      : axis_(axis), width_(strip_width), bin_(bin) {
    if (points.empty()) return;
    lo_ = hi_ = points[0];
    for (const auto& p : points) lo_ = lo_.cwiseMin(p), hi_ = hi_.cwiseMax(p);
    num_strips_ = static_cast<int>((hi_[axis_] - lo_[axis_]) / width_) + 1;
    num_bins_ = static_cast<int>((hi_[1 - axis_] - lo_[1 - axis_]) / bin_) + 1;
    start_.assign(static_cast<size_t>(num_strips_) * num_bins_ + 1, 0);
    std::vector<size_t> cell_of(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      cell_of[i] = Cell(Strip(points[i][axis_]), Bin(points[i][1 - axis_]));
      ++start_[cell_of[i] + 1];
    }
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    index_.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i) index_[static_cast<size_t>(fill[cell_of[i]]++)] = static_cast<int>(i);
  }

  // Calls visit(point index) for every point of the strips overlapping [s0, s1] (along the
  // axis) in the bins overlapping [u0, u1] (the other coordinate); possibly a few more.
  template <typename Visit>
  void VisitBox(double s0, double s1, double u0, double u1, const Visit& visit) const {
    if (num_strips_ == 0 || s1 < lo_[axis_] || s0 > hi_[axis_]) return;
    for (int strip = Strip(s0); strip <= Strip(s1); ++strip) VisitStrip(strip, u0, u1, visit);
  }

  // Calls visit for every point within `half_width` of the line l . (x, y, 1) = 0 (|l_xy| = 1),
  // once per point, plus the strip's slack; the line must not be parallel to the strips
  // (l's coefficient of the other coordinate non-zero).
  template <typename Visit>
  void VisitBand(const Eigen::Vector3d& line, double half_width, const Visit& visit) const {
    const double ks = line[axis_], ku = line[1 - axis_], c = line.z();
    const double across = half_width / std::abs(ku);
    for (int strip = 0; strip < num_strips_; ++strip) {
      const double s0 = lo_[axis_] + strip * width_, s1 = s0 + width_;
      const double v0 = -(ks * s0 + c) / ku, v1 = -(ks * s1 + c) / ku;
      VisitStrip(strip, std::min(v0, v1) - across, std::max(v0, v1) + across, visit);
    }
  }

 private:
  template <typename Visit>
  void VisitStrip(int strip, double u0, double u1, const Visit& visit) const {
    if (u1 < lo_[1 - axis_] || u0 > hi_[1 - axis_]) return;
    const int end = start_[Cell(strip, Bin(u1)) + 1];
    for (int k = start_[Cell(strip, Bin(u0))]; k < end; ++k) visit(index_[static_cast<size_t>(k)]);
  }
  int Strip(double s) const { return std::clamp(static_cast<int>((s - lo_[axis_]) / width_), 0, num_strips_ - 1); }
  int Bin(double u) const { return std::clamp(static_cast<int>((u - lo_[1 - axis_]) / bin_), 0, num_bins_ - 1); }
  size_t Cell(int strip, int bin) const { return static_cast<size_t>(strip) * num_bins_ + bin; }

  int axis_;
  double width_, bin_;
  Eigen::Vector2d lo_ = Eigen::Vector2d::Zero(), hi_ = Eigen::Vector2d::Zero();
  int num_strips_ = 0, num_bins_ = 0;
  std::vector<int> start_, index_;
};

int SquaredDistance(const uint8_t* a, const uint8_t* b) {
  int sum = 0;
  for (int k = 0; k < 128; ++k) {
    const int d = static_cast<int>(a[k]) - static_cast<int>(b[k]);
    sum += d * d;
  }
  return sum;
}

// Two smallest descriptor distances seen by one feature and the index of the smallest.
struct Nearest {
  int d1 = std::numeric_limits<int>::max(), d2 = std::numeric_limits<int>::max(), index = -1;
  void Add(int d, int j) {
    if (d < d1 || (d == d1 && j < index)) d2 = d1, d1 = d, index = j;
    else if (d < d2) d2 = d;
  }
  // The best index if it passes the distance and ratio tests, else -1.
  int Passing(double max_d2, double ratio2) const {
    if (index < 0 || d1 > max_d2) return -1;
    if (d2 != std::numeric_limits<int>::max() && !(d1 < ratio2 * d2)) return -1;
    return index;
  }
};

// Line l / |l_xy| (so that l . (x, y, 1) is a signed distance in pixels), or zero if degenerate.
Eigen::Vector3d NormalizedLine(const Eigen::Vector3d& l) {
  const double n = std::hypot(l.x(), l.y());
  return n > 0 ? Eigen::Vector3d(l / n) : Eigen::Vector3d::Zero();
}

// Every pair (i, j) consistent with the geometry within t in both images, visited once: the
// candidates of image 1's feature i are found through the grid over image 2, and both i's and j's
// nearest are updated from the one distance computed.
void NearestUnderGeometry(const std::vector<Eigen::Vector2d>& points1, const Descriptors& descriptors1,
                          const std::vector<Eigen::Vector2d>& points2, const Descriptors& descriptors2,
                          const GuidedGeometry& geometry, double t, std::vector<Nearest>* nearest12,
                          std::vector<Nearest>* nearest21) {
  // Strips across x for lines closer to horizontal, across y for the others; strips of 4 band
  // widths keep the slack of a 45-degree line within a strip small.
  const double width = std::max(4.0, 4.0 * t), bin = std::max(1.0, 0.5 * t);
  const StripIndex strips_x(points2, 0, width, bin), strips_y(points2, 1, width, bin);
  // Per feature of image 2: its epipolar line in image 1 (F^T x2), or its transfer H^-1 x2.
  std::vector<Eigen::Vector3d> back(points2.size());
  const Eigen::Matrix3d H_inverse = geometry.use_homography ? Eigen::Matrix3d(geometry.H.inverse()) : Eigen::Matrix3d::Zero();
  for (size_t j = 0; j < points2.size(); ++j) {
    if (!geometry.use_homography) {
      back[j] = NormalizedLine(geometry.F.transpose() * points2[j].homogeneous());
    } else {
      const Eigen::Vector3d q = H_inverse * points2[j].homogeneous();
      back[j] = q.z() != 0 ? Eigen::Vector3d(q.x() / q.z(), q.y() / q.z(), 1) : Eigen::Vector3d::Zero();
    }
  }
  for (size_t i = 0; i < points1.size(); ++i) {
    const Eigen::Vector2d& x1 = points1[i];
    const uint8_t* row1 = descriptors1.row(static_cast<Eigen::Index>(i)).data();
    Eigen::Vector3d forward;  // line F x1, or the transfer H x1
    const auto visit = [&](int j) {
      const Eigen::Vector2d& x2 = points2[static_cast<size_t>(j)];
      const Eigen::Vector3d& b = back[static_cast<size_t>(j)];
      if (geometry.use_homography) {
        if (b.z() == 0 || (forward.head<2>() - x2).norm() > t || (b.head<2>() - x1).norm() > t) return;
      } else if (std::abs(forward.dot(x2.homogeneous())) > t || std::abs(b.dot(x1.homogeneous())) > t) {
        return;
      }
      const int d = SquaredDistance(row1, descriptors2.row(j).data());
      (*nearest12)[i].Add(d, j);
      (*nearest21)[static_cast<size_t>(j)].Add(d, static_cast<int>(i));
    };
    if (geometry.use_homography) {
      const Eigen::Vector3d p = geometry.H * x1.homogeneous();
      if (p.z() == 0) continue;
      forward = Eigen::Vector3d(p.x() / p.z(), p.y() / p.z(), 1);
      strips_x.VisitBox(forward.x() - t, forward.x() + t, forward.y() - t, forward.y() + t, visit);
    } else {
      forward = NormalizedLine(geometry.F * x1.homogeneous());
      if (forward.head<2>().isZero()) continue;
      if (std::abs(forward.y()) >= std::abs(forward.x())) strips_x.VisitBand(forward, t, visit);
      else strips_y.VisitBand(forward, t, visit);
    }
  }
}

}  // namespace

std::vector<FeatureMatch> GuidedMatches(const std::vector<Eigen::Vector2d>& points1, const Descriptors& descriptors1,
                                        const std::vector<Eigen::Vector2d>& points2, const Descriptors& descriptors2,
                                        const GuidedGeometry& geometry, const GuidedMatchingOptions& options) {
  options.Check();
  PSFM_CHECK(points1.size() == static_cast<size_t>(descriptors1.rows()));
  PSFM_CHECK(points2.size() == static_cast<size_t>(descriptors2.rows()));
  std::vector<FeatureMatch> matches;
  if (points1.empty() || points2.empty()) return matches;
  if (geometry.use_homography && std::abs(geometry.H.determinant()) < 1e-12) return matches;
  std::vector<Nearest> nearest12(points1.size()), nearest21(points2.size());
  NearestUnderGeometry(points1, descriptors1, points2, descriptors2, geometry, options.max_error_px, &nearest12,
                       &nearest21);
  const double max_d2 = std::pow(options.max_distance * 512.0, 2);  // uint8 RootSIFT rows: norm 512
  const double ratio2 = options.max_ratio * options.max_ratio;
  std::vector<int> best12(points1.size()), best21(points2.size());
  for (size_t i = 0; i < best12.size(); ++i) best12[i] = nearest12[i].Passing(max_d2, ratio2);
  for (size_t j = 0; j < best21.size(); ++j) best21[j] = nearest21[j].Passing(max_d2, ratio2);
  for (size_t i = 0; i < best12.size(); ++i) {
    const int j = best12[i];
    if (j < 0) continue;
    if (options.cross_check && best21[static_cast<size_t>(j)] != static_cast<int>(i)) continue;
    matches.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(j)});
  }
  return matches;
}

}  // namespace psfm
