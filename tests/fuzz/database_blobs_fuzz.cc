// libFuzzer target: the workspace database's rows as another tool (or a damaged file) may hold
// them: camera params, image rows, keypoint / descriptor / match / two-view-geometry blobs with
// arbitrary rows, cols, sizes and SQLite value types, read through psfm::Database.
//
// The database is created once, in $TMPDIR, with COLMAP's columns but without types or NOT NULL
// constraints (what CheckSchema accepts from a foreign file); every input rewrites its rows.
#include <sqlite3.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <fuzzer/FuzzedDataProvider.h>

#include "core/check.h"
#include "features/database.h"

namespace {

struct FuzzDatabase {
  std::string path;
  sqlite3* raw = nullptr;
  std::unique_ptr<psfm::Database> db;

  FuzzDatabase() {
    const char* tmp = std::getenv("TMPDIR");
    path = std::string(tmp != nullptr ? tmp : "/tmp") + "/psfm_fuzz_db_" + std::to_string(::getpid()) + ".db";
    std::filesystem::remove(path);
    if (sqlite3_open(path.c_str(), &raw) != SQLITE_OK) std::abort();
    Exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=OFF;"
         "CREATE TABLE cameras (camera_id, model, width, height, params, prior_focal_length);"
         "CREATE TABLE images (image_id, name, camera_id, prior_qw, prior_qx, prior_qy, prior_qz, prior_tx, "
         "prior_ty, prior_tz);"
         "CREATE TABLE keypoints (image_id, rows, cols, data);"
         "CREATE TABLE descriptors (image_id, rows, cols, data);"
         "CREATE TABLE matches (pair_id, rows, cols, data);"
         "CREATE TABLE two_view_geometries (pair_id, rows, cols, data, config, F, E, H, qvec, tvec);");
    db = std::make_unique<psfm::Database>(path, true);
  }
  ~FuzzDatabase() {
    db.reset();
    sqlite3_close(raw);
    std::filesystem::remove(path);
    std::filesystem::remove(path + "-wal");
    std::filesystem::remove(path + "-shm");
  }
  void Exec(const char* sql) {
    if (sqlite3_exec(raw, sql, nullptr, nullptr, nullptr) != SQLITE_OK) std::abort();
  }
};

// Binds a value of a fuzzer-chosen SQLite type (mostly the expected one).
void BindValue(sqlite3_stmt* stmt, int col, FuzzedDataProvider* in, bool blob_expected) {
  const int kind = in->ConsumeIntegralInRange(0, 9);
  if (kind == 0) {
    sqlite3_bind_null(stmt, col);
  } else if (kind == 1) {
    sqlite3_bind_double(stmt, col, in->ConsumeFloatingPoint<double>());
  } else if (kind == 2) {
    const std::string text = in->ConsumeRandomLengthString(64);
    sqlite3_bind_text(stmt, col, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
  } else if (blob_expected || kind == 3) {
    const std::string blob = in->ConsumeRandomLengthString(1 << 12);
    sqlite3_bind_blob(stmt, col, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
  } else if (kind < 6) {  // small integers: the plausible rows / cols / model values and their neighbours
    sqlite3_bind_int64(stmt, col, in->ConsumeIntegralInRange<int64_t>(-2, 8));
  } else if (kind == 6) {
    sqlite3_bind_int64(stmt, col, in->ConsumeIntegralInRange<int64_t>(-3, 140));
  } else {
    sqlite3_bind_int64(stmt, col, in->ConsumeIntegral<int64_t>());
  }
}

// Inserts one row into `table` with `num_cols` values; column k is a blob column if bit k of
// blob_mask is set. Id columns (the first `fixed` values) are bound to `ids`.
void InsertRow(sqlite3* raw, const char* sql, int num_cols, unsigned blob_mask, const std::vector<int64_t>& ids,
               FuzzedDataProvider* in) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(raw, sql, -1, &stmt, nullptr) != SQLITE_OK) std::abort();
  for (int k = 0; k < num_cols; ++k) {
    if (static_cast<size_t>(k) < ids.size()) sqlite3_bind_int64(stmt, k + 1, ids[k]);
    else BindValue(stmt, k + 1, in, (blob_mask >> k) & 1u);
  }
  if (sqlite3_step(stmt) != SQLITE_DONE) std::abort();
  sqlite3_finalize(stmt);
}

template <typename Fn>
void Try(const Fn& fn) {
  try {
    fn();
  } catch (const psfm::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static FuzzDatabase fdb;
  FuzzedDataProvider in(data, size);
  fdb.Exec("BEGIN; DELETE FROM cameras; DELETE FROM images; DELETE FROM keypoints; DELETE FROM descriptors;"
           "DELETE FROM matches; DELETE FROM two_view_geometries;");
  const psfm::image_pair_t pair = psfm::PairId(1, 2);
  InsertRow(fdb.raw, "INSERT INTO cameras VALUES (?,?,?,?,?,?)", 6, 1u << 4, {1}, &in);
  InsertRow(fdb.raw, "INSERT INTO images VALUES (?,?,?,?,?,?,?,?,?,?)", 10, 0, {1}, &in);
  InsertRow(fdb.raw, "INSERT INTO keypoints VALUES (?,?,?,?)", 4, 1u << 3, {1}, &in);
  InsertRow(fdb.raw, "INSERT INTO descriptors VALUES (?,?,?,?)", 4, 1u << 3, {1}, &in);
  InsertRow(fdb.raw, "INSERT INTO matches VALUES (?,?,?,?)", 4, 1u << 3, {static_cast<int64_t>(pair)}, &in);
  InsertRow(fdb.raw, "INSERT INTO two_view_geometries VALUES (?,?,?,?,?,?,?,?,?,?)", 10, 0x3E8u,
            {static_cast<int64_t>(pair)}, &in);
  fdb.Exec("COMMIT");

  const psfm::Database& db = *fdb.db;
  Try([&] { db.ReadAllCameras(); });
  Try([&] { db.ReadCamera(1); });
  Try([&] { db.ReadAllImages(); });
  Try([&] { db.ReadImageByName("a.jpg"); });
  Try([&] {
    const auto keypoints = db.ReadKeypoints(1);
    if (keypoints.size() != db.NumKeypoints(1)) __builtin_trap();  // rows and blob agree once read
  });
  Try([&] { db.ReadDescriptors(1); });
  Try([&] { db.ReadMatches(1, 2); });
  Try([&] { db.ReadMatches(2, 1); });
  Try([&] { db.ReadTwoViewGeometry(1, 2); });
  Try([&] { db.ReadTwoViewGeometry(2, 1); });
  Try([&] { db.ReadTwoViewGeometryNumInliers(); });
  Try([&] { db.ReadInlierMatchesAmong({1, 2}); });
  Try([&] { db.ReadInlierMatchesBetween({1}, {2}); });
  return 0;
}
