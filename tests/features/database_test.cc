#include "features/database.h"

#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "core/check.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

using testing::FeaturesTempDir;

void ExecSql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

std::string QuerySql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::string out;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK)
      while (sqlite3_step(stmt) == SQLITE_ROW)
        out += std::string(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0))) + "\n";
    sqlite3_finalize(stmt);
  }
  sqlite3_close(db);
  return out;
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string InputErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Database, CamerasRoundTrip) {
  FeaturesTempDir dir;
  Camera pinhole = Camera::Pinhole(kInvalidCameraId, 4000, 3000, 3500, 3510, 2000.5, 1500.25);
  Camera brown = pinhole;
  brown.params[kK1] = -0.1;
  brown.params[kK2] = 0.02;
  brown.params[kP1] = 1e-4;
  brown.params[kP2] = -2e-4;
  brown.params[kK3] = 0.003;
  camera_t id1, id2;
  {
    Database db(dir.File("db.db"));
    id1 = db.WriteCamera(pinhole, true);
    id2 = db.WriteCamera(brown, false);
    EXPECT_EQ(id1, 1u);
    EXPECT_EQ(id2, 2u);
  }
  Database db(dir.File("db.db"), /*must_exist=*/true);
  const std::vector<Camera> cameras = db.ReadAllCameras();
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(db.NumCameras(), 2u);
  EXPECT_EQ(cameras[0].camera_id, id1);
  EXPECT_EQ(cameras[0].width, 4000);
  EXPECT_EQ(cameras[0].height, 3000);
  EXPECT_EQ(cameras[0].params, pinhole.params);
  EXPECT_EQ(cameras[1].params, brown.params);
  EXPECT_TRUE(db.ReadCameraPriorFocalLength(id1));
  EXPECT_FALSE(db.ReadCameraPriorFocalLength(id2));
  EXPECT_FALSE(db.ReadCamera(99).has_value());
  Camera updated = *db.ReadCamera(id1);
  updated.params[kFx] = 3600;
  db.UpdateCamera(updated);
  EXPECT_EQ(db.ReadCamera(id1)->params[kFx], 3600);
}

TEST(Database, ImagesRoundTripWithGpsPrior) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  const camera_t cam = db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 100, 80, 120, 120, 50, 40));
  ImageRecord a;
  a.name = "dir/a.jpg";
  a.camera_id = cam;
  a.gps_prior = Eigen::Vector3d(46.5, 6.6, 420.25);
  ImageRecord b;
  b.name = "b.jpg";
  b.camera_id = cam;
  a.image_id = db.WriteImage(a);
  b.image_id = db.WriteImage(b);
  EXPECT_EQ(a.image_id, 1u);
  EXPECT_EQ(b.image_id, 2u);
  EXPECT_EQ(db.NumImages(), 2u);
  const auto images = db.ReadAllImages();
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].name, "dir/a.jpg");
  EXPECT_EQ(images[0].gps_prior, a.gps_prior);
  EXPECT_FALSE(images[1].HasGpsPrior());
  EXPECT_EQ(db.ReadImageByName("b.jpg")->image_id, 2u);
  EXPECT_FALSE(db.ReadImageByName("c.jpg").has_value());
  // Names are unique (COLMAP's constraint).
  EXPECT_THROW(db.WriteImage(b), InputError);
}

TEST(Database, RollbackDiscardsAndNestedCommitKeeps) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  const camera_t cam = db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5));
  {
    DatabaseTransaction outer(&db);
    ImageRecord image;
    image.name = "x";
    image.camera_id = cam;
    db.WriteImage(image);
    {
      DatabaseTransaction inner(&db);
      image.name = "y";
      db.WriteImage(image);
      // inner destroyed without Commit: only "y" is rolled back
    }
    outer.Commit();
  }
  EXPECT_TRUE(db.ReadImageByName("x").has_value());
  EXPECT_FALSE(db.ReadImageByName("y").has_value());
  {
    DatabaseTransaction t(&db);
    ImageRecord image;
    image.name = "z";
    image.camera_id = cam;
    db.WriteImage(image);
  }
  EXPECT_FALSE(db.ReadImageByName("z").has_value());
}

TEST(Database, ReadsHandMadeColmapDatabase) {
  FeaturesTempDir dir;
  const std::string path = dir.File("colmap.db");
  // COLMAP 3.8's schema, written with raw SQL, then rows with COLMAP's blob layouts.
  ExecSql(path,
          "CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, model INTEGER NOT NULL, "
          "width INTEGER NOT NULL, height INTEGER NOT NULL, params BLOB, prior_focal_length INTEGER NOT NULL);"
          "CREATE TABLE images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT NOT NULL UNIQUE, "
          "camera_id INTEGER NOT NULL, prior_qw REAL, prior_qx REAL, prior_qy REAL, prior_qz REAL, prior_tx REAL, "
          "prior_ty REAL, prior_tz REAL, CONSTRAINT image_id_check CHECK(image_id >= 0 and image_id < 2147483647), "
          "FOREIGN KEY(camera_id) REFERENCES cameras(camera_id));"
          "CREATE UNIQUE INDEX index_name ON images(name);"
          "CREATE TABLE keypoints (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, cols INTEGER "
          "NOT NULL, data BLOB, FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);"
          "CREATE TABLE descriptors (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, cols INTEGER "
          "NOT NULL, data BLOB, FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);"
          "CREATE TABLE matches (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, cols INTEGER NOT "
          "NULL, data BLOB);"
          "CREATE TABLE two_view_geometries (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, cols "
          "INTEGER NOT NULL, data BLOB, config INTEGER NOT NULL, F BLOB, E BLOB, H BLOB, qvec BLOB, tvec BLOB);"
          // SIMPLE_RADIAL (model 2): f, cx, cy, k
          "INSERT INTO cameras VALUES(1, 2, 640, 480, X'" +
              [] {
                const double p[4] = {500.0, 320.0, 240.0, -0.05};
                std::string hex;
                const unsigned char* b = reinterpret_cast<const unsigned char*>(p);
                char buf[3];
                for (size_t i = 0; i < sizeof(p); ++i) {
                  std::snprintf(buf, sizeof(buf), "%02X", b[i]);
                  hex += buf;
                }
                return hex;
              }() +
              "', 1);"
              "INSERT INTO images VALUES(1, 'a.jpg', 1, NULL, NULL, NULL, NULL, 46.0, 7.0, 500.0);"
              "INSERT INTO images VALUES(2, 'b.jpg', 1, NULL, NULL, NULL, NULL, NULL, NULL, NULL);");
  // Keypoints as 4-column rows (x, y, scale, orientation) and descriptors, via bound blobs.
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  const float kp4[8] = {10.5f, 20.5f, 2.0f, 0.5f, 30.f, 40.f, 3.0f, -1.0f};
  sqlite3_prepare_v2(raw, "INSERT INTO keypoints VALUES(1, 2, 4, ?)", -1, &stmt, nullptr);
  sqlite3_bind_blob(stmt, 1, kp4, sizeof(kp4), SQLITE_STATIC);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_DONE);
  sqlite3_finalize(stmt);
  const float kp2[4] = {1.f, 2.f, 3.f, 4.f};
  sqlite3_prepare_v2(raw, "INSERT INTO keypoints VALUES(2, 2, 2, ?)", -1, &stmt, nullptr);
  sqlite3_bind_blob(stmt, 1, kp2, sizeof(kp2), SQLITE_STATIC);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_DONE);
  sqlite3_finalize(stmt);
  std::vector<uint8_t> desc(2 * 128);
  for (size_t i = 0; i < desc.size(); ++i) desc[i] = static_cast<uint8_t>(i % 251);
  sqlite3_prepare_v2(raw, "INSERT INTO descriptors VALUES(1, 2, 128, ?)", -1, &stmt, nullptr);
  sqlite3_bind_blob(stmt, 1, desc.data(), static_cast<int>(desc.size()), SQLITE_STATIC);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_DONE);
  sqlite3_finalize(stmt);
  // Inlier matches of pair (1, 2): pair_id = 1 * 2147483647 + 2; F row-major.
  const uint32_t inliers[4] = {0, 1, 1, 0};
  const double F[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  sqlite3_prepare_v2(raw, "INSERT INTO two_view_geometries VALUES(2147483649, 2, 2, ?, 3, ?, NULL, NULL, NULL, NULL)",
                     -1, &stmt, nullptr);
  sqlite3_bind_blob(stmt, 1, inliers, sizeof(inliers), SQLITE_STATIC);
  sqlite3_bind_blob(stmt, 2, F, sizeof(F), SQLITE_STATIC);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_DONE);
  sqlite3_finalize(stmt);
  sqlite3_close(raw);

  Database db(path, true);
  const auto camera = db.ReadCamera(1);
  ASSERT_TRUE(camera.has_value());
  EXPECT_EQ(camera->fx(), 500.0);
  EXPECT_EQ(camera->fy(), 500.0);
  EXPECT_EQ(camera->cx(), 320.0);
  EXPECT_EQ(camera->params[kK1], -0.05);
  const auto images = db.ReadAllImages();
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].gps_prior, Eigen::Vector3d(46.0, 7.0, 500.0));
  const auto k1 = db.ReadKeypoints(1);
  ASSERT_EQ(k1.size(), 2u);
  EXPECT_EQ(k1[1].x, 30.f);
  EXPECT_EQ(k1[1].scale, 3.0f);
  EXPECT_EQ(k1[1].orientation, -1.0f);
  const auto k2 = db.ReadKeypoints(2);
  ASSERT_EQ(k2.size(), 2u);
  EXPECT_EQ(k2[1].x, 3.f);
  EXPECT_EQ(k2[1].y, 4.f);
  const Descriptors d = db.ReadDescriptors(1);
  ASSERT_EQ(d.rows(), 2);
  EXPECT_EQ(d(1, 5), desc[128 + 5]);
  const auto tvg = db.ReadTwoViewGeometry(1, 2);
  ASSERT_TRUE(tvg.has_value());
  EXPECT_EQ(tvg->config, TwoViewConfig::kUncalibrated);
  EXPECT_EQ(tvg->F(0, 1), 2.0);
  EXPECT_EQ(tvg->F(1, 0), 4.0);
  ASSERT_EQ(tvg->inliers.size(), 2u);
  EXPECT_EQ(tvg->inliers[0], (FeatureMatch{0, 1}));
  EXPECT_EQ(db.ReadTwoViewGeometryNumInliers(), (std::vector<std::pair<image_pair_t, int>>{{2147483649ULL, 2}}));
}

TEST(Database, CorruptFileIsInputError) {
  FeaturesTempDir dir;
  const std::string path = dir.File("random.db");
  {
    std::ofstream out(path, std::ios::binary);
    std::mt19937 rng(5);
    for (int i = 0; i < 8192; ++i) out.put(static_cast<char>(rng() & 0xFF));
  }
  try {
    Database db(path);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  // A file with a valid SQLite header but garbage pages.
  const std::string half = dir.File("half.db");
  {
    Database db(half);
    db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5));
  }
  {
    std::fstream f(half, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(100);
    for (int i = 0; i < 3000; ++i) f.put(static_cast<char>(0xA5));
  }
  EXPECT_THROW(Database db(half), InputError);
}

TEST(Database, ForeignSqliteFileIsInputError) {
  FeaturesTempDir dir;
  const std::string path = dir.File("foreign.db");
  ExecSql(path, "CREATE TABLE customers (id INTEGER, name TEXT); INSERT INTO customers VALUES(1, 'x');");
  try {
    Database db(path);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("customers"), std::string::npos);
  }
  // A table named like COLMAP's but with other columns.
  const std::string other = dir.File("other.db");
  ExecSql(other, "CREATE TABLE images (id INTEGER, file TEXT);");
  EXPECT_THROW(Database db(other), InputError);
}

// A database whose two_view_geometries spans many pages, one leaf page overwritten: every
// read that reaches the page is an InputError naming the file and the check to run, never a
// silently shorter table (the loops used to stop at the first non-row result).
TEST(Database, CorruptPageMidTableIsInputErrorNotShortRead) {
  FeaturesTempDir dir;
  const std::string path = dir.File("db.db");
  {
    Database db(path);
    std::vector<FeatureMatch> inliers(100);
    for (uint32_t i = 0; i < inliers.size(); ++i) inliers[i] = {i, i};
    TwoViewGeometryRecord g;
    g.config = TwoViewConfig::kCalibrated;
    g.inliers = inliers;
    for (image_t i = 1; i <= 66; ++i) db.WriteTwoViewGeometry(i, i + 100, g);
    EXPECT_EQ(db.ReadTwoViewGeometryNumInliers().size(), 66u);
  }
  ASSERT_FALSE(std::filesystem::exists(path + "-wal"));  // checkpointed on close
  const size_t num_pages = std::filesystem::file_size(path) / 4096;
  ASSERT_GT(num_pages, 12u);
  {
    // The table was written last: the pages before the end are its leaves.
    std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(static_cast<std::streamoff>((num_pages - 4) * 4096));
    for (int i = 0; i < 16; ++i) f.put(static_cast<char>(0xFF));
  }
  ASSERT_NE(QuerySql(path, "PRAGMA integrity_check"), "ok\n");  // the file is corrupt indeed
  Database db(path, DatabaseMode::kReadOnly);  // schema pages are intact: opening works
  for (const auto& read : std::vector<std::function<void()>>{
           [&] { db.ReadTwoViewGeometryNumInliers(); }, [&] { db.ReadTwoViewGeometryPairIds(); },
           [&] { db.NumVerifiedPairs(); }, [&] { db.ReadInlierMatchesAmong({1, 2, 3}); },
           [&] { db.QuickCheck(); }}) {
    const std::string error = InputErrorOf(read);
    EXPECT_NE(error.find(path), std::string::npos) << error;
    EXPECT_NE(error.find("corrupt"), std::string::npos) << error;
    EXPECT_NE(error.find("PRAGMA integrity_check"), std::string::npos) << error;
  }
  // The statement was reset: the connection stays usable for rows before the bad page.
  EXPECT_TRUE(db.ReadTwoViewGeometry(1, 101).has_value());
}

TEST(Database, QuickCheckPassesOnHealthyDatabase) {
  FeaturesTempDir dir;
  Database db(dir.File("db.db"));
  db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5));
  EXPECT_NO_THROW(db.QuickCheck());
}

// Another tool's database (two of COLMAP's tables, rollback journal): read-only opening
// refuses it by name and leaves the file byte for byte as it was, in its journal mode.
TEST(Database, ReadOnlyNeverChangesSchemaOrJournalMode) {
  FeaturesTempDir dir;
  const std::string partial = dir.File("partial.db");
  ExecSql(partial,
          "CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, model INTEGER NOT NULL, "
          "width INTEGER NOT NULL, height INTEGER NOT NULL, params BLOB, prior_focal_length INTEGER NOT NULL);"
          "CREATE TABLE images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT NOT NULL UNIQUE, "
          "camera_id INTEGER NOT NULL, prior_qw REAL, prior_qx REAL, prior_qy REAL, prior_qz REAL, prior_tx REAL, "
          "prior_ty REAL, prior_tz REAL);");
  const std::string before = FileBytes(partial);
  const std::string error = InputErrorOf([&] { Database db(partial, DatabaseMode::kReadOnly); });
  EXPECT_NE(error.find(partial), std::string::npos) << error;
  EXPECT_NE(error.find("no table"), std::string::npos) << error;
  EXPECT_EQ(FileBytes(partial), before);
  EXPECT_EQ(QuerySql(partial, "PRAGMA journal_mode"), "delete\n");
  EXPECT_FALSE(std::filesystem::exists(partial + "-wal"));

  // A complete database in rollback-journal mode: read, and a write attempt refused.
  const std::string full = dir.File("full.db");
  {
    Database db(full);
    db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5));
  }
  ExecSql(full, "PRAGMA journal_mode=DELETE;");
  const std::string full_before = FileBytes(full);
  {
    Database db(full, DatabaseMode::kReadOnly);
    EXPECT_TRUE(db.read_only());
    EXPECT_EQ(db.NumCameras(), 1u);
    EXPECT_NO_THROW(db.QuickCheck());
    const std::string write_error =
        InputErrorOf([&] { db.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5)); });
    EXPECT_NE(write_error.find("read-only"), std::string::npos) << write_error;
  }
  EXPECT_EQ(FileBytes(full), full_before);
  EXPECT_EQ(QuerySql(full, "PRAGMA journal_mode"), "delete\n");
  EXPECT_EQ(QuerySql(full, "SELECT count(*) FROM cameras"), "1\n");
  // A read-write opening does switch to WAL (and is what writing commands use).
  { Database db(full, DatabaseMode::kReadWrite); }
  EXPECT_EQ(QuerySql(full, "PRAGMA journal_mode"), "wal\n");
  EXPECT_THROW(Database db(dir.File("missing.db"), DatabaseMode::kReadOnly), InputError);
}

// Cluster jobs open the database immutable (no locks, no -wal/-shm files: network file
// systems). Such a reader does not see what a writer left in the -wal file until the writer
// checkpoints; a path with URI characters ('?', '%', '#') still names the file.
TEST(Database, ImmutableSeesCheckpointedWritesOnlyAndCreatesNoFiles) {
  FeaturesTempDir dir;
  const std::string path = dir.File("odd?name%20#1.db");
  {
    Database writer(path);
    writer.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5));
    writer.Checkpoint();
    writer.WriteCamera(Camera::Pinhole(kInvalidCameraId, 20, 20, 10, 10, 5, 5));  // in the -wal file only
    {
      Database reader(path, DatabaseMode::kImmutable);
      EXPECT_TRUE(reader.read_only());
      EXPECT_EQ(reader.NumCameras(), 1u);
    }
    writer.Checkpoint();
    EXPECT_EQ(std::filesystem::file_size(path + "-wal"), 0u);
    Database reader(path, DatabaseMode::kImmutable);
    EXPECT_EQ(reader.NumCameras(), 2u);
  }
  // No writer: the reader leaves no file beside the database and cannot write.
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
  const std::string before = FileBytes(path);
  {
    Database reader(path, DatabaseMode::kImmutable);
    EXPECT_EQ(reader.NumCameras(), 2u);
    EXPECT_THROW(reader.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5)), InputError);
    EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
    EXPECT_FALSE(std::filesystem::exists(path + "-shm"));
  }
  EXPECT_EQ(FileBytes(path), before);
}

// The cluster runs' gather steps: one writer with exclusive locking keeps the WAL index in the
// process (no -shm file, so it works on network file systems); after it closes, immutable
// readers see everything and nothing is left beside the database.
TEST(Database, ExclusiveWriterLeavesNoSharedMemoryFile) {
  FeaturesTempDir dir;
  const std::string path = dir.File("exclusive.db");
  {
    Database writer(path, DatabaseMode::kExclusive);  // created
    EXPECT_FALSE(writer.read_only());
    writer.WriteCamera(Camera::Pinhole(kInvalidCameraId, 10, 10, 10, 10, 5, 5));
    EXPECT_FALSE(std::filesystem::exists(path + "-shm"));
    writer.Checkpoint();
  }
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
  EXPECT_FALSE(std::filesystem::exists(path + "-shm"));
  {
    Database again(path, DatabaseMode::kExclusive);  // reopened: the content is kept
    EXPECT_EQ(again.NumCameras(), 1u);
  }
  Database reader(path, DatabaseMode::kImmutable);
  EXPECT_EQ(reader.NumCameras(), 1u);
}

TEST(Database, MustExist) {
  FeaturesTempDir dir;
  EXPECT_THROW(Database db(dir.File("missing.db"), true), InputError);
}

}  // namespace
}  // namespace psfm
