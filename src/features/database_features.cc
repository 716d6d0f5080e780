// Keypoints, descriptors, matches and two-view geometries of the workspace database (COLMAP 3.8
// BLOB layouts). Connection and schema handling are in database.cc.
//
// ReadInlierMatchesAmong / Between: one scan of two_view_geometries (pair_id, rows, data) with
// the image sets held in a hash set in C++, filtering each pair id by decoding it; blobs of
// non-selected pairs are never copied (SQLite reads their pages, which is sequential I/O). This
// is O(#verified pairs) per call, independent of the subset size, and avoids temp tables.
#include <sqlite3.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <unordered_set>

#include "core/check.h"
#include "features/database.h"

namespace psfm {
namespace {

template <typename T>
std::vector<T> BlobAt(sqlite3_stmt* stmt, int col) {
  const int bytes = sqlite3_column_bytes(stmt, col);
  const void* data = sqlite3_column_blob(stmt, col);
  std::vector<T> out(static_cast<size_t>(bytes) / sizeof(T));
  if (data != nullptr && !out.empty()) std::memcpy(out.data(), data, out.size() * sizeof(T));
  return out;
}

Eigen::Matrix3d Matrix3dAt(sqlite3_stmt* stmt, int col) {
  const std::vector<double> v = BlobAt<double>(stmt, col);
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  if (v.size() == 9) m = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
  return m;
}

void BindMatrix3d(sqlite3_stmt* stmt, int col, const Eigen::Matrix3d& m) {
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> row_major = m;
  sqlite3_bind_blob(stmt, col, row_major.data(), 9 * sizeof(double), SQLITE_TRANSIENT);
}

std::vector<uint32_t> MatchesToBlob(const std::vector<FeatureMatch>& matches, bool swap) {
  std::vector<uint32_t> data(2 * matches.size());
  for (size_t i = 0; i < matches.size(); ++i) {
    data[2 * i] = swap ? matches[i].idx2 : matches[i].idx1;
    data[2 * i + 1] = swap ? matches[i].idx1 : matches[i].idx2;
  }
  return data;
}

std::vector<FeatureMatch> MatchesFromRow(sqlite3_stmt* stmt, int rows_col, int data_col, bool swap,
                                         const std::string& what) {
  const int rows = sqlite3_column_int(stmt, rows_col);
  const int cols = sqlite3_column_int(stmt, rows_col + 1);
  if (rows == 0) return {};
  const std::vector<uint32_t> data = BlobAt<uint32_t>(stmt, data_col);
  if (cols != 2 || data.size() != static_cast<size_t>(rows) * 2)
    throw InputError(what + ": match blob is " + std::to_string(rows) + "x" + std::to_string(cols) + " with " +
                     std::to_string(data.size()) + " values, expected rows x 2 uint32");
  std::vector<FeatureMatch> matches(rows);
  for (int r = 0; r < rows; ++r)
    matches[r] = swap ? FeatureMatch{data[2 * r + 1], data[2 * r]} : FeatureMatch{data[2 * r], data[2 * r + 1]};
  return matches;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Keypoints and descriptors
// ---------------------------------------------------------------------------------------------

void Database::WriteKeypoints(image_t image_id, const std::vector<Keypoint>& keypoints) {
  // COLMAP FeatureKeypoint affine shape: [a11 a12; a21 a22] = scale * [cos -sin; sin cos].
  std::vector<float> data(6 * keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const Keypoint& k = keypoints[i];
    const float c = std::cos(k.orientation), s = std::sin(k.orientation);
    float* row = &data[6 * i];
    row[0] = k.x;
    row[1] = k.y;
    row[2] = k.scale * c;
    row[3] = -k.scale * s;
    row[4] = k.scale * s;
    row[5] = k.scale * c;
  }
  sqlite3_stmt* stmt = Prepare("INSERT OR REPLACE INTO keypoints(image_id, rows, cols, data) VALUES(?, ?, 6, ?)");
  sqlite3_bind_int64(stmt, 1, image_id);
  sqlite3_bind_int64(stmt, 2, static_cast<sqlite3_int64>(keypoints.size()));
  sqlite3_bind_blob(stmt, 3, data.data(), static_cast<int>(data.size() * sizeof(float)), SQLITE_TRANSIENT);
  StepDone(stmt);
}

void Database::WriteDescriptors(image_t image_id, const Descriptors& descriptors) {
  sqlite3_stmt* stmt = Prepare("INSERT OR REPLACE INTO descriptors(image_id, rows, cols, data) VALUES(?, ?, 128, ?)");
  sqlite3_bind_int64(stmt, 1, image_id);
  sqlite3_bind_int64(stmt, 2, descriptors.rows());
  sqlite3_bind_blob(stmt, 3, descriptors.data(), static_cast<int>(descriptors.size()), SQLITE_TRANSIENT);
  StepDone(stmt);
}

std::vector<Keypoint> Database::ReadKeypoints(image_t image_id) const {
  sqlite3_stmt* stmt = Prepare("SELECT rows, cols, data FROM keypoints WHERE image_id=?");
  sqlite3_bind_int64(stmt, 1, image_id);
  std::vector<Keypoint> keypoints;
  if (Step(stmt)) {
    const int64_t rows64 = sqlite3_column_int64(stmt, 0);  // as NumKeypoints reads it
    const int rows = static_cast<int>(rows64), cols = sqlite3_column_int(stmt, 1);
    const std::vector<float> data = BlobAt<float>(stmt, 2);
    sqlite3_reset(stmt);
    const std::string what = "database " + path_ + ": keypoints of image " + std::to_string(image_id);
    if (rows64 < 0 || rows64 > std::numeric_limits<int>::max())
      throw InputError(what + " have an invalid row count " + std::to_string(rows64));
    if (rows > 0 && cols != 2 && cols != 4 && cols != 6)
      throw InputError(what + " have " + std::to_string(cols) + " columns (expected 2, 4 or 6)");
    if (data.size() != static_cast<size_t>(rows) * cols)
      throw InputError(what + ": blob size does not match rows x cols");
    keypoints.resize(rows);
    for (int r = 0; r < rows; ++r) {
      const float* row = &data[static_cast<size_t>(r) * cols];
      Keypoint& k = keypoints[r];
      k.x = row[0];
      k.y = row[1];
      if (cols == 4) {
        k.scale = row[2];
        k.orientation = row[3];
      } else if (cols == 6) {  // COLMAP FeatureKeypoint::ComputeScale / ComputeOrientation
        k.scale = 0.5f * (std::hypot(row[2], row[4]) + std::hypot(row[3], row[5]));
        k.orientation = std::atan2(row[4], row[2]);
      }
    }
  }
  sqlite3_reset(stmt);
  return keypoints;
}

Descriptors Database::ReadDescriptors(image_t image_id) const {
  sqlite3_stmt* stmt = Prepare("SELECT rows, cols, data FROM descriptors WHERE image_id=?");
  sqlite3_bind_int64(stmt, 1, image_id);
  Descriptors descriptors(0, 128);
  if (Step(stmt)) {
    const int rows = sqlite3_column_int(stmt, 0), cols = sqlite3_column_int(stmt, 1);
    const int bytes = sqlite3_column_bytes(stmt, 2);
    const void* data = sqlite3_column_blob(stmt, 2);
    const std::string what = "database " + path_ + ": descriptors of image " + std::to_string(image_id);
    if (rows > 0 && cols != 128) {
      sqlite3_reset(stmt);
      throw InputError(what + " have " + std::to_string(cols) + " columns (expected 128 uint8)");
    }
    if (static_cast<size_t>(bytes) != static_cast<size_t>(rows) * 128) {
      sqlite3_reset(stmt);
      throw InputError(what + ": blob size does not match rows x 128");
    }
    descriptors.resize(rows, 128);
    if (rows > 0) std::memcpy(descriptors.data(), data, bytes);
  }
  sqlite3_reset(stmt);
  return descriptors;
}

bool Database::ExistsKeypoints(image_t image_id) const {
  sqlite3_stmt* stmt = Prepare("SELECT 1 FROM keypoints WHERE image_id=?");
  sqlite3_bind_int64(stmt, 1, image_id);
  const bool exists = Step(stmt);
  sqlite3_reset(stmt);
  return exists;
}

bool Database::ExistsDescriptors(image_t image_id) const {
  sqlite3_stmt* stmt = Prepare("SELECT 1 FROM descriptors WHERE image_id=?");
  sqlite3_bind_int64(stmt, 1, image_id);
  const bool exists = Step(stmt);
  sqlite3_reset(stmt);
  return exists;
}

size_t Database::NumKeypoints(image_t image_id) const {
  sqlite3_stmt* stmt = Prepare("SELECT rows FROM keypoints WHERE image_id=?");
  sqlite3_bind_int64(stmt, 1, image_id);
  size_t n = 0;
  if (Step(stmt)) n = static_cast<size_t>(sqlite3_column_int64(stmt, 0));
  sqlite3_reset(stmt);
  return n;
}

// ---------------------------------------------------------------------------------------------
// Matches and two-view geometries
// ---------------------------------------------------------------------------------------------

void Database::WriteMatches(image_t image_id1, image_t image_id2, const std::vector<FeatureMatch>& matches) {
  PSFM_CHECK(image_id1 != image_id2);
  const std::vector<uint32_t> data = MatchesToBlob(matches, image_id1 > image_id2);
  sqlite3_stmt* stmt = Prepare("INSERT OR REPLACE INTO matches(pair_id, rows, cols, data) VALUES(?, ?, 2, ?)");
  sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(PairId(image_id1, image_id2)));
  sqlite3_bind_int64(stmt, 2, static_cast<sqlite3_int64>(matches.size()));
  sqlite3_bind_blob(stmt, 3, data.data(), static_cast<int>(data.size() * sizeof(uint32_t)), SQLITE_TRANSIENT);
  StepDone(stmt);
}

std::vector<FeatureMatch> Database::ReadMatches(image_t image_id1, image_t image_id2) const {
  sqlite3_stmt* stmt = Prepare("SELECT rows, cols, data FROM matches WHERE pair_id=?");
  sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(PairId(image_id1, image_id2)));
  std::vector<FeatureMatch> matches;
  if (Step(stmt)) {
    try {
      matches = MatchesFromRow(stmt, 0, 2, image_id1 > image_id2, "database " + path_ + ": matches");
    } catch (...) {
      sqlite3_reset(stmt);
      throw;
    }
  }
  sqlite3_reset(stmt);
  return matches;
}

bool Database::ExistsMatches(image_t image_id1, image_t image_id2) const {
  sqlite3_stmt* stmt = Prepare("SELECT 1 FROM matches WHERE pair_id=?");
  sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(PairId(image_id1, image_id2)));
  const bool exists = Step(stmt);
  sqlite3_reset(stmt);
  return exists;
}

void Database::WriteTwoViewGeometry(image_t image_id1, image_t image_id2, const TwoViewGeometryRecord& geometry) {
  PSFM_CHECK(image_id1 != image_id2);
  const bool swap = image_id1 > image_id2;
  // Stored for (smaller id, larger id): swapping the images transposes F and E and inverts H.
  const Eigen::Matrix3d F = swap ? Eigen::Matrix3d(geometry.F.transpose()) : geometry.F;
  const Eigen::Matrix3d E = swap ? Eigen::Matrix3d(geometry.E.transpose()) : geometry.E;
  Eigen::Matrix3d H = geometry.H;
  if (swap && H.determinant() != 0) H = H.inverse().eval();
  const std::vector<uint32_t> data = MatchesToBlob(geometry.inliers, swap);
  sqlite3_stmt* stmt = Prepare(
      "INSERT OR REPLACE INTO two_view_geometries(pair_id, rows, cols, data, config, F, E, H, qvec, tvec) "
      "VALUES(?, ?, 2, ?, ?, ?, ?, ?, ?, ?)");
  sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(PairId(image_id1, image_id2)));
  sqlite3_bind_int64(stmt, 2, static_cast<sqlite3_int64>(geometry.inliers.size()));
  sqlite3_bind_blob(stmt, 3, data.data(), static_cast<int>(data.size() * sizeof(uint32_t)), SQLITE_TRANSIENT);
  sqlite3_bind_int(stmt, 4, static_cast<int>(geometry.config));
  BindMatrix3d(stmt, 5, F);
  BindMatrix3d(stmt, 6, E);
  BindMatrix3d(stmt, 7, H);
  const double qvec[4] = {1, 0, 0, 0}, tvec[3] = {0, 0, 0};  // relative pose is not stored by psfm
  sqlite3_bind_blob(stmt, 8, qvec, sizeof(qvec), SQLITE_TRANSIENT);
  sqlite3_bind_blob(stmt, 9, tvec, sizeof(tvec), SQLITE_TRANSIENT);
  StepDone(stmt);
}

std::optional<TwoViewGeometryRecord> Database::ReadTwoViewGeometry(image_t image_id1, image_t image_id2) const {
  sqlite3_stmt* stmt = Prepare("SELECT rows, cols, data, config, F, E, H FROM two_view_geometries WHERE pair_id=?");
  sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(PairId(image_id1, image_id2)));
  std::optional<TwoViewGeometryRecord> record;
  if (Step(stmt)) {
    const bool swap = image_id1 > image_id2;
    TwoViewGeometryRecord r;
    try {
      r.inliers = MatchesFromRow(stmt, 0, 2, swap, "database " + path_ + ": two_view_geometries");
    } catch (...) {
      sqlite3_reset(stmt);
      throw;
    }
    r.config = static_cast<TwoViewConfig>(sqlite3_column_int(stmt, 3));
    r.F = Matrix3dAt(stmt, 4);
    r.E = Matrix3dAt(stmt, 5);
    r.H = Matrix3dAt(stmt, 6);
    if (swap) {
      r.F.transposeInPlace();
      r.E.transposeInPlace();
      if (r.H.determinant() != 0) r.H = r.H.inverse().eval();
    }
    record = std::move(r);
  }
  sqlite3_reset(stmt);
  return record;
}

bool Database::ExistsTwoViewGeometry(image_t image_id1, image_t image_id2) const {
  sqlite3_stmt* stmt = Prepare("SELECT 1 FROM two_view_geometries WHERE pair_id=?");
  sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(PairId(image_id1, image_id2)));
  const bool exists = Step(stmt);
  sqlite3_reset(stmt);
  return exists;
}

std::vector<std::pair<image_pair_t, int>> Database::ReadTwoViewGeometryNumInliers() const {
  sqlite3_stmt* stmt = Prepare("SELECT pair_id, rows FROM two_view_geometries WHERE rows > 0 ORDER BY pair_id");
  std::vector<std::pair<image_pair_t, int>> out;
  while (Step(stmt))
    out.emplace_back(static_cast<image_pair_t>(sqlite3_column_int64(stmt, 0)), sqlite3_column_int(stmt, 1));
  sqlite3_reset(stmt);
  return out;
}

std::vector<FeatureMatch> Database::ReadInlierMatches(image_pair_t pair_id) const {
  sqlite3_stmt* stmt = Prepare("SELECT rows, cols, data FROM two_view_geometries WHERE pair_id=?");
  sqlite3_bind_int64(stmt, 1, static_cast<sqlite3_int64>(pair_id));
  std::vector<FeatureMatch> matches;
  if (Step(stmt)) {
    try {
      matches = MatchesFromRow(stmt, 0, 2, false, "database " + path_ + ": two_view_geometries");
    } catch (...) {
      sqlite3_reset(stmt);
      throw;
    }
  }
  sqlite3_reset(stmt);
  return matches;
}

std::vector<image_pair_t> Database::ReadPairIds(const char* table) const {
  const std::string sql = std::string("SELECT pair_id FROM ") + table + " ORDER BY pair_id";
  sqlite3_stmt* stmt = Prepare(sql.c_str());
  std::vector<image_pair_t> out;
  while (Step(stmt)) out.push_back(static_cast<image_pair_t>(sqlite3_column_int64(stmt, 0)));
  sqlite3_reset(stmt);
  return out;
}

std::vector<image_pair_t> Database::ReadMatchedPairIds() const { return ReadPairIds("matches"); }
std::vector<image_pair_t> Database::ReadTwoViewGeometryPairIds() const { return ReadPairIds("two_view_geometries"); }

std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>> Database::ReadInlierMatchesFiltered(
    const std::function<bool(image_t, image_t)>& keep) const {
  sqlite3_stmt* stmt =
      Prepare("SELECT pair_id, rows, cols, data FROM two_view_geometries WHERE rows > 0 ORDER BY pair_id");
  std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>> out;
  try {
    while (Step(stmt)) {
      const image_pair_t pair_id = static_cast<image_pair_t>(sqlite3_column_int64(stmt, 0));
      const auto [id1, id2] = PairIdToImages(pair_id);
      if (!keep(id1, id2)) continue;  // the blob column is not fetched for skipped pairs
      out.emplace_back(pair_id, MatchesFromRow(stmt, 1, 3, false, "database " + path_ + ": two_view_geometries"));
    }
  } catch (...) {
    sqlite3_reset(stmt);
    throw;
  }
  sqlite3_reset(stmt);
  return out;
}

std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>> Database::ReadInlierMatchesAmong(
    const std::vector<image_t>& image_ids) const {
  const std::unordered_set<image_t> set(image_ids.begin(), image_ids.end());
  return ReadInlierMatchesFiltered([&](image_t a, image_t b) { return set.count(a) > 0 && set.count(b) > 0; });
}

std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>> Database::ReadInlierMatchesBetween(
    const std::vector<image_t>& a, const std::vector<image_t>& b) const {
  const std::unordered_set<image_t> set_a(a.begin(), a.end()), set_b(b.begin(), b.end());
  return ReadInlierMatchesFiltered([&](image_t i, image_t j) {
    return (set_a.count(i) > 0 && set_b.count(j) > 0) || (set_b.count(i) > 0 && set_a.count(j) > 0);
  });
}

}  // namespace psfm
