// Regression tests for inputs found by the libFuzzer targets (tests/fuzz/) in the features
// layer's readers (database_blobs_fuzz): rows of a database written by another tool.
#include <sqlite3.h>

#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "core/check.h"
#include "features/database.h"
#include "testing/features_images.h"

namespace psfm {
namespace {

using testing::FeaturesTempDir;

void ExecSql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
  sqlite3_free(err);
  sqlite3_close(db);
}

// COLMAP's columns without psfm's NOT NULL constraints: accepted by the schema check.
std::string ForeignDatabase(const FeaturesTempDir& dir) {
  const std::string path = dir.File("foreign.db");
  ExecSql(path,
          "CREATE TABLE cameras (camera_id, model, width, height, params, prior_focal_length);"
          "CREATE TABLE images (image_id, name, camera_id, prior_qw, prior_qx, prior_qy, prior_qz, prior_tx, "
          "prior_ty, prior_tz);"
          "CREATE TABLE keypoints (image_id, rows, cols, data);"
          "CREATE TABLE descriptors (image_id, rows, cols, data);");
  return path;
}

std::string MessageOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// An image row with a NULL name made std::string read a null pointer (SEGV).
TEST(DatabaseFuzzRegression, NullImageNameIsAnInputError) {
  FeaturesTempDir dir;
  const std::string path = ForeignDatabase(dir);
  ExecSql(path, "INSERT INTO images VALUES (3, NULL, 1, NULL, NULL, NULL, NULL, 1, 2, 3);");
  const Database db(path, true);
  EXPECT_NE(MessageOf([&] { db.ReadAllImages(); }).find("image 3 has no name"), std::string::npos);
  EXPECT_NE(MessageOf([&] { db.ReadAllImages(); }).find(path), std::string::npos);
}

// rows = -1 with cols = 0 (or rows = cols = -1 and a 4-byte blob, whose size matches the
// wrapped product) passed the size check and resized the keypoints to 2^64 - 1:
// std::length_error, an "internal error" instead of a message naming the database.
TEST(DatabaseFuzzRegression, NegativeKeypointRowsAreAnInputError) {
  FeaturesTempDir dir;
  const std::string path = ForeignDatabase(dir);
  ExecSql(path, "INSERT INTO keypoints VALUES (1, -1, 0, NULL); INSERT INTO keypoints VALUES (2, -1, -1, x'00000000');"
                "INSERT INTO keypoints VALUES (3, 4294967297, 2, x'0000803f00000040');");
  const Database db(path, true);
  // rows = 2^32 + 1 was read as 1 by ReadKeypoints while NumKeypoints said 4294967297.
  EXPECT_NE(MessageOf([&] { db.ReadKeypoints(3); }).find("invalid row count 4294967297"), std::string::npos);
  for (image_t id : {1u, 2u}) {
    const std::string msg = MessageOf([&] { db.ReadKeypoints(id); });
    EXPECT_NE(msg.find("keypoints of image " + std::to_string(id) + " have an invalid row count -1"), std::string::npos)
        << msg;
  }
}

}  // namespace
}  // namespace psfm
