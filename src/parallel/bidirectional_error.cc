#include "parallel/bidirectional_error.h"

#include <memory>

#include "core/check.h"

namespace psfm {

BidirectionalReprojectionError::BidirectionalReprojectionError(const Reconstruction& source,
                                                               const Reconstruction& reference,
                                                               const std::vector<CommonPoint>& common) {
  pairs_.reserve(common.size());
  source_xyz_.reserve(common.size());
  reference_xyz_.reserve(common.size());
  for (const CommonPoint& c : common) {
    const Point3D& s = source.points3D.at(c.source_point3D_id);
    const Point3D& r = reference.points3D.at(c.reference_point3D_id);
    PairViews views;
    AddViews(reference, r, &views.reference_views);
    AddViews(source, s, &views.source_views);
    pairs_.push_back(std::move(views));
    source_xyz_.push_back(s.xyz);
    reference_xyz_.push_back(r.xyz);
  }
}

void BidirectionalReprojectionError::AddViews(const Reconstruction& rec, const Point3D& point,
                                              std::vector<View>* views) {
  for (const TrackElement& el : point.track) {
    const Image& image = rec.images.at(el.image_id);
    if (!image.registered) continue;
    const Camera& camera = rec.cameras.at(image.camera_id);
    size_t index = cameras_.size();
    for (size_t k = 0; k < cameras_.size(); ++k)
      if (cameras_[k].camera_id == camera.camera_id && cameras_[k].params == camera.params) index = k;
    if (index == cameras_.size()) cameras_.push_back(camera);
    views->push_back({image.cam_from_world, index, image.points2D.at(el.point2D_idx).xy});
  }
}

bool BidirectionalReprojectionError::SumSquared(const std::vector<View>& views, const Eigen::Vector3d& xyz,
                                                double* sum) const {
  for (const View& v : views) {
    Eigen::Vector2d uv;
    if (!ProjectToImage(cameras_[v.camera_index], v.cam_from_world * xyz, &uv)) return false;
    *sum += (uv - v.observed).squaredNorm();
  }
  return true;
}

double BidirectionalReprojectionError::SquaredError(const Sim3d& ref_from_source, size_t i) const {
  PSFM_CHECK(i < pairs_.size());
  const PairViews& p = pairs_[i];
  const size_t n = p.reference_views.size() + p.source_views.size();
  if (n == 0) return kBehindPenalty;
  double sum = 0;
  if (!SumSquared(p.reference_views, ref_from_source * source_xyz_[i], &sum)) return kBehindPenalty;
  if (!SumSquared(p.source_views, ref_from_source.Inverse() * reference_xyz_[i], &sum)) return kBehindPenalty;
  return sum / static_cast<double>(n);
}

SimilarityResidual BidirectionalReprojectionError::AsResidual() const {
  auto self = std::make_shared<BidirectionalReprojectionError>(*this);
  return [self](const Sim3d& ref_from_source, size_t i) { return self->SquaredError(ref_from_source, i); };
}

}  // namespace psfm
