// The workspace database: one SQLite file with COLMAP's schema (3.8), so a database written by
// psfm opens in COLMAP and one written by COLMAP is a valid psfm input.
//   tables cameras, images, keypoints, descriptors, matches, two_view_geometries
//   pair_id = image_id1 * 2147483647 + image_id2 with image_id1 < image_id2 (PairId below)
//   keypoints: rows x 6 float32 (x, y, a11, a12, a21, a22); 2- and 4-column rows are read too
//   descriptors: rows x 128 uint8; matches / inlier matches: rows x 2 uint32
//   images.prior_tx/ty/tz hold the EXIF GPS (latitude deg, longitude deg, altitude m) as
//   COLMAP 3.8's feature extractor does; NaN when unknown.
// Writes happen inside explicit transactions; an interrupted run leaves a usable database.
// Every SQLite error while reading is an InputError naming the file (a corrupt page is never
// read as the end of a table); commands that only read open the file with kReadOnly.
#pragma once

#include <array>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/types.h"
#include "geometry/camera.h"
#include "geometry/two_view.h"

struct sqlite3;
struct sqlite3_stmt;

namespace psfm {

constexpr uint64_t kMaxNumImages = 2147483647;

inline image_pair_t PairId(image_t a, image_t b) {
  if (a > b) std::swap(a, b);
  return static_cast<image_pair_t>(a) * kMaxNumImages + b;
}
inline std::pair<image_t, image_t> PairIdToImages(image_pair_t pair_id) {
  const image_t b = static_cast<image_t>(pair_id % kMaxNumImages);
  const image_t a = static_cast<image_t>((pair_id - b) / kMaxNumImages);
  return {a, b};
}

struct Keypoint {
  float x = 0, y = 0;        // pixels (OpenCV convention)
  float scale = 1;           // SIFT scale, pixels
  float orientation = 0;     // radians
};

using Descriptors = Eigen::Matrix<uint8_t, Eigen::Dynamic, 128, Eigen::RowMajor>;

struct FeatureMatch {
  point2D_t idx1 = kInvalidPoint2DIdx;
  point2D_t idx2 = kInvalidPoint2DIdx;
  bool operator==(const FeatureMatch& o) const { return idx1 == o.idx1 && idx2 == o.idx2; }
};

struct ImageRecord {
  image_t image_id = kInvalidImageId;  // assigned by WriteImage when invalid
  std::string name;                    // relative to the image folder
  camera_t camera_id = kInvalidCameraId;
  // EXIF GPS prior: latitude (deg), longitude (deg), altitude (m); NaN when unknown.
  Eigen::Vector3d gps_prior = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  bool HasGpsPrior() const { return gps_prior.allFinite(); }
};

// What two_view_geometries stores for a pair (matches in the order image_id1 < image_id2).
struct TwoViewGeometryRecord {
  TwoViewConfig config = TwoViewConfig::kUndefined;
  std::vector<FeatureMatch> inliers;
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero(), E = Eigen::Matrix3d::Zero(), H = Eigen::Matrix3d::Zero();
};

// How a Database is opened; callers choose.
enum class DatabaseMode {
  kCreate,     // read-write; the file and missing COLMAP tables are created (extract, synth-block)
  kReadWrite,  // read-write; the file must exist (match); missing COLMAP tables are created
  kReadOnly,   // SQLITE_OPEN_READONLY; the file must exist with all six COLMAP tables; schema,
               // journal mode and content are never changed (database --info, pairs, graph, map)
  kExclusive,  // as kCreate, with SQLite's EXCLUSIVE locking mode set before the first access:
               // no -shm file (the WAL index lives in this process), so a single writer works on a
               // network file system; other connections cannot open the file until this one
               // closes (the cluster runs' gather steps, one at a time by their dependencies)
  kImmutable,  // read only through SQLite's `immutable=1` URI: no locks, no -wal/-shm files, so it
               // works on network file systems (cluster jobs). The file must not change while
               // open, and content still in a -wal file is not seen (the writer checkpoints first)
};

class Database {
 public:
  // Opens a database. Throws InputError naming the path if the file is not SQLite, is corrupt,
  // or has tables that are not COLMAP's schema (or, read-only, lacks one of them). Read-write
  // connections switch the file to WAL journaling.
  explicit Database(const std::string& path, DatabaseMode mode = DatabaseMode::kCreate);
  // Shorthand: must_exist ? kReadWrite : kCreate.
  Database(const std::string& path, bool must_exist)
      : Database(path, must_exist ? DatabaseMode::kReadWrite : DatabaseMode::kCreate) {}
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::string& path() const { return path_; }
  bool read_only() const { return mode_ == DatabaseMode::kReadOnly || mode_ == DatabaseMode::kImmutable; }
  // Moves every committed transaction from the -wal file into the database file and empties the
  // -wal file (PRAGMA wal_checkpoint(TRUNCATE)), so that kImmutable readers see all of it.
  // Read-write connections only.
  void Checkpoint();

  // Runs `PRAGMA quick_check` (reads every page once: seconds per GB); throws InputError naming
  // the file and the first problem when the database is corrupt. For the start of long runs.
  void QuickCheck() const;

  // Transactions (nestable: only the outermost commits).
  void BeginTransaction();
  void CommitTransaction();
  void RollbackTransaction();

  // Cameras. WriteCamera assigns a new id when camera.camera_id is invalid and returns it.
  camera_t WriteCamera(const Camera& camera, bool prior_focal_length = false);
  void UpdateCamera(const Camera& camera);
  std::vector<Camera> ReadAllCameras() const;
  std::optional<Camera> ReadCamera(camera_t camera_id) const;
  // The cameras.prior_focal_length flag (true: focal length from EXIF or a camera file).
  bool ReadCameraPriorFocalLength(camera_t camera_id) const;
  size_t NumCameras() const;

  // Images.
  image_t WriteImage(const ImageRecord& image);
  std::vector<ImageRecord> ReadAllImages() const;  // sorted by image_id
  std::optional<ImageRecord> ReadImageByName(const std::string& name) const;
  size_t NumImages() const;

  // Features.
  void WriteKeypoints(image_t image_id, const std::vector<Keypoint>& keypoints);
  void WriteDescriptors(image_t image_id, const Descriptors& descriptors);
  std::vector<Keypoint> ReadKeypoints(image_t image_id) const;
  Descriptors ReadDescriptors(image_t image_id) const;
  bool ExistsKeypoints(image_t image_id) const;
  bool ExistsDescriptors(image_t image_id) const;
  size_t NumKeypoints(image_t image_id) const;  // rows, without reading the blob

  // Raw (putative) matches and verified geometries, one row per pair.
  void WriteMatches(image_t image_id1, image_t image_id2, const std::vector<FeatureMatch>& matches);
  std::vector<FeatureMatch> ReadMatches(image_t image_id1, image_t image_id2) const;  // in the caller's order
  bool ExistsMatches(image_t image_id1, image_t image_id2) const;
  void WriteTwoViewGeometry(image_t image_id1, image_t image_id2, const TwoViewGeometryRecord& geometry);
  std::optional<TwoViewGeometryRecord> ReadTwoViewGeometry(image_t image_id1, image_t image_id2) const;
  bool ExistsTwoViewGeometry(image_t image_id1, image_t image_id2) const;
  // Pair ids and inlier counts of every verified pair (rows > 0), without reading blobs.
  std::vector<std::pair<image_pair_t, int>> ReadTwoViewGeometryNumInliers() const;
  // Inlier matches of every verified pair whose two images are both in `image_ids` (sorted or
  // not); the on-demand loader of the mapper and of merging. Matches are ordered id1 < id2.
  std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>> ReadInlierMatchesAmong(
      const std::vector<image_t>& image_ids) const;
  // Same, for pairs with exactly one image in `a` and the other in `b`.
  std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>> ReadInlierMatchesBetween(
      const std::vector<image_t>& a, const std::vector<image_t>& b) const;
  // Implementation of both (documented in database_features.cc): one scan of the verified pairs'
  // ids, filtered in C++; only the blobs of kept pairs are copied.
  // Inlier matches of one pair read by its key (pair_id is the table's primary key: one B-tree
  // lookup), ordered id1 < id2; empty when the pair is unknown or unverified. The lookup index of
  // merging's on-demand source (parallel/match_source.h).
  std::vector<FeatureMatch> ReadInlierMatches(image_pair_t pair_id) const;

  // Pair ids present in matches / two_view_geometries (any row count), sorted; for resuming.
  std::vector<image_pair_t> ReadMatchedPairIds() const;
  std::vector<image_pair_t> ReadTwoViewGeometryPairIds() const;
  size_t NumMatchedPairs() const;   // rows of matches
  size_t NumVerifiedPairs() const;  // rows of two_view_geometries with at least one inlier

  // Not thread-safe: one thread at a time per Database object.

 private:
  struct StatementCache;
  void Exec(const std::string& sql) const;
  void CheckSchema() const;
  sqlite3_stmt* Prepare(const char* sql) const;  // cached, reset, bindings cleared
  // The one way statements are stepped: true for a row, false when done; any other result
  // resets the statement and throws InputError (ThrowError).
  bool Step(sqlite3_stmt* stmt) const;
  void StepDone(sqlite3_stmt* stmt) const;  // Step expecting no row (writes), then reset
  // InputError naming the file for SQLite result code rc: corruption says so and how to check.
  [[noreturn]] void ThrowError(int rc, const std::string& doing) const;
  Camera CameraFromRow(sqlite3_stmt* stmt) const;
  size_t CountRows(const char* sql) const;
  std::vector<image_pair_t> ReadPairIds(const char* table) const;
  std::vector<std::pair<image_pair_t, std::vector<FeatureMatch>>> ReadInlierMatchesFiltered(
      const std::function<bool(image_t, image_t)>& keep) const;

  std::string path_;
  DatabaseMode mode_ = DatabaseMode::kCreate;
  sqlite3* db_ = nullptr;
  int transaction_depth_ = 0;
  std::unique_ptr<StatementCache> cache_;
};

// RAII transaction: commits on Commit(), rolls back if destroyed without it.
class DatabaseTransaction {
 public:
  explicit DatabaseTransaction(Database* db) : db_(db) { db_->BeginTransaction(); }
  ~DatabaseTransaction() {
    if (db_ != nullptr) db_->RollbackTransaction();
  }
  void Commit() {
    db_->CommitTransaction();
    db_ = nullptr;
  }

 private:
  Database* db_;
};

}  // namespace psfm
