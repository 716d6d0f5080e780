// SQLite adapter of the workspace database (COLMAP 3.8 schema). See database.h.
//
// Connection settings: WAL journal + synchronous=NORMAL (an interrupted process or a crash loses
// at most the transactions not yet committed; committed ones survive and the file stays valid),
// foreign keys on, a 60 s busy timeout so two psfm processes can share one database.
// A Database object is not thread-safe: callers serialise access (the extraction and matching
// drivers do so with a mutex / by doing all I/O on one thread).
#include "features/database.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <unordered_set>

#include "core/check.h"

namespace psfm {

// Prepared statements, cached by SQL text.
struct Database::StatementCache {
  std::map<std::string, sqlite3_stmt*> statements;
};

namespace {

constexpr const char* kSchemaSql =
    "CREATE TABLE IF NOT EXISTS cameras (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, "
    "model INTEGER NOT NULL, width INTEGER NOT NULL, height INTEGER NOT NULL, params BLOB, "
    "prior_focal_length INTEGER NOT NULL);"
    "CREATE TABLE IF NOT EXISTS images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, "
    "name TEXT NOT NULL UNIQUE, camera_id INTEGER NOT NULL, prior_qw REAL, prior_qx REAL, prior_qy REAL, "
    "prior_qz REAL, prior_tx REAL, prior_ty REAL, prior_tz REAL, "
    "CONSTRAINT image_id_check CHECK(image_id >= 0 and image_id < 2147483647), "
    "FOREIGN KEY(camera_id) REFERENCES cameras(camera_id));"
    "CREATE UNIQUE INDEX IF NOT EXISTS index_name ON images(name);"
    "CREATE TABLE IF NOT EXISTS keypoints (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, "
    "cols INTEGER NOT NULL, data BLOB, FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);"
    "CREATE TABLE IF NOT EXISTS descriptors (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, "
    "cols INTEGER NOT NULL, data BLOB, FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);"
    "CREATE TABLE IF NOT EXISTS matches (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, "
    "cols INTEGER NOT NULL, data BLOB);"
    "CREATE TABLE IF NOT EXISTS two_view_geometries (pair_id INTEGER PRIMARY KEY NOT NULL, "
    "rows INTEGER NOT NULL, cols INTEGER NOT NULL, data BLOB, config INTEGER NOT NULL, F BLOB, E BLOB, "
    "H BLOB, qvec BLOB, tvec BLOB);";

// Columns psfm needs in each COLMAP table (a table missing one is a foreign schema).
const std::map<std::string, std::vector<std::string>>& RequiredColumns() {
  static const std::map<std::string, std::vector<std::string>> columns = {
      {"cameras", {"camera_id", "model", "width", "height", "params", "prior_focal_length"}},
      {"images", {"image_id", "name", "camera_id", "prior_tx", "prior_ty", "prior_tz"}},
      {"keypoints", {"image_id", "rows", "cols", "data"}},
      {"descriptors", {"image_id", "rows", "cols", "data"}},
      {"matches", {"pair_id", "rows", "cols", "data"}},
      {"two_view_geometries", {"pair_id", "rows", "cols", "data", "config", "F", "E", "H"}}};
  return columns;
}

// file:PATH?immutable=1 with the URI's reserved characters of PATH percent-encoded.
std::string ImmutableUri(const std::string& path) {
  std::string uri = "file:";
  for (const char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      char hex[4];
      std::snprintf(hex, sizeof(hex), "%%%02X", static_cast<unsigned char>(c));
      uri += hex;
    } else {
      uri += c;
    }
  }
  return uri + "?immutable=1";
}

bool HasSqliteHeader(const std::string& path, bool* exists_nonempty) {
  std::ifstream file(path, std::ios::binary);
  *exists_nonempty = false;
  if (!file) return true;
  char header[16] = {};
  file.read(header, sizeof(header));
  if (file.gcount() == 0) return true;  // empty file: SQLite treats it as a new database
  *exists_nonempty = true;
  return file.gcount() == 16 && std::memcmp(header, "SQLite format 3\0", 16) == 0;
}

// Reads a BLOB column as a vector of T (empty for NULL).
template <typename T>
std::vector<T> ColumnBlob(sqlite3_stmt* stmt, int col) {
  const int bytes = sqlite3_column_bytes(stmt, col);
  const void* data = sqlite3_column_blob(stmt, col);
  std::vector<T> out(static_cast<size_t>(bytes) / sizeof(T));
  if (data != nullptr && !out.empty()) std::memcpy(out.data(), data, out.size() * sizeof(T));
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Connection, schema, statements
// ---------------------------------------------------------------------------------------------

Database::Database(const std::string& path, DatabaseMode mode)
    : path_(path), mode_(mode), cache_(new StatementCache) {
  bool exists_nonempty = false;
  if (!HasSqliteHeader(path, &exists_nonempty))
    throw InputError("database " + path + ": not an SQLite database (bad file header)");
  if (mode != DatabaseMode::kCreate && mode != DatabaseMode::kExclusive && !exists_nonempty)
    throw InputError("database " + path + ": file does not exist or is empty");
  const bool read_only = mode == DatabaseMode::kReadOnly || mode == DatabaseMode::kImmutable;
  const int flags = read_only                          ? SQLITE_OPEN_READONLY
                    : mode == DatabaseMode::kReadWrite ? SQLITE_OPEN_READWRITE
                                                       : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const std::string target = mode == DatabaseMode::kImmutable ? ImmutableUri(path) : path;
  if (sqlite3_open_v2(target.c_str(), &db_, flags | (mode == DatabaseMode::kImmutable ? SQLITE_OPEN_URI : 0),
                      nullptr) != SQLITE_OK) {
    const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError("database " + path + ": cannot open (" + msg + ")");
  }
  sqlite3_busy_timeout(db_, 60000);
  try {
    if (mode == DatabaseMode::kExclusive) Exec("PRAGMA locking_mode=EXCLUSIVE;");
    CheckSchema();
    // Per-connection settings only; journal_mode=WAL is stored in the file, so read-write only.
    Exec("PRAGMA foreign_keys=ON; PRAGMA temp_store=MEMORY;");
    if (!read_only) {
      Exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;");
      Exec(kSchemaSql);
    }
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Database::~Database() {
  for (auto& [sql, stmt] : cache_->statements) sqlite3_finalize(stmt);
  if (db_ != nullptr) {
    if (transaction_depth_ > 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
  }
}

void Database::ThrowError(int rc, const std::string& doing) const {
  const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
  const std::string head = "database " + path_ + ": ";
  switch (rc & 0xFF) {
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      throw InputError(head + "the database is corrupt (" + msg + ", while " + doing +
                       "); check it with: sqlite3 " + path_ + " \"PRAGMA integrity_check\"");
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw InputError(head + "locked by another process for more than 60 s (" + msg + ", while " + doing + ")");
    case SQLITE_READONLY:
      throw InputError(head + "cannot write (" + msg + ", while " + doing + ")" +
                       (read_only() ? "; it was opened read-only" : ""));
    default:
      throw InputError(head + doing + " failed (" + msg + ")");
  }
}

void Database::Exec(const std::string& sql) const {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
  sqlite3_free(err);
  if (rc != SQLITE_OK) ThrowError(rc, "running " + sql.substr(0, 40));
}

namespace {
struct FinalizeStatement {
  void operator()(sqlite3_stmt* stmt) const { sqlite3_finalize(stmt); }
};
using OwnedStatement = std::unique_ptr<sqlite3_stmt, FinalizeStatement>;
}  // namespace

void Database::CheckSchema() const {
  // Reading sqlite_master fails on a corrupt file ("file is not a database").
  std::set<std::string> tables;
  {
    sqlite3_stmt* raw = nullptr;
    const int rc = sqlite3_prepare_v2(db_, "SELECT name FROM sqlite_master WHERE type='table'", -1, &raw, nullptr);
    OwnedStatement stmt(raw);
    if (rc != SQLITE_OK) ThrowError(rc, "reading the list of tables");
    while (Step(stmt.get())) tables.insert(reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 0)));
  }
  tables.erase("sqlite_sequence");
  int num_colmap = 0;
  for (const auto& [table, columns] : RequiredColumns()) {
    if (tables.count(table) == 0) continue;
    ++num_colmap;
    std::set<std::string> have;
    const std::string sql = "PRAGMA table_info(" + table + ")";
    sqlite3_stmt* raw = nullptr;
    const int rc = sqlite3_prepare_v2(db_, sql.c_str(), -1, &raw, nullptr);
    OwnedStatement stmt(raw);
    if (rc != SQLITE_OK) ThrowError(rc, "reading the columns of table " + table);
    while (Step(stmt.get())) have.insert(reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 1)));
    for (const auto& c : columns)
      if (have.count(c) == 0)
        throw InputError("database " + path_ + ": table " + table + " has no column " + c +
                         " (not a COLMAP/psfm workspace database)");
  }
  if (num_colmap == 0 && !tables.empty())
    throw InputError("database " + path_ + ": SQLite file with foreign tables (e.g. " + *tables.begin() +
                     "), not a COLMAP/psfm workspace database");
  if (read_only())
    for (const auto& [table, columns] : RequiredColumns())
      if (tables.count(table) == 0)
        throw InputError("database " + path_ + ": has no table " + table +
                         " (not a complete COLMAP/psfm workspace database; it was opened read-only and "
                         "not changed)");
}

void Database::Checkpoint() {
  PSFM_CHECK(!read_only());
  PSFM_CHECK(transaction_depth_ == 0);
  Exec("PRAGMA wal_checkpoint(TRUNCATE);");
}

void Database::QuickCheck() const {
  sqlite3_stmt* raw = nullptr;
  const int rc = sqlite3_prepare_v2(db_, "PRAGMA quick_check(5)", -1, &raw, nullptr);
  OwnedStatement stmt(raw);
  if (rc != SQLITE_OK) ThrowError(rc, "PRAGMA quick_check");
  std::string problems;
  while (Step(stmt.get())) {
    const std::string line = reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 0));
    if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
  }
  if (!problems.empty())
    throw InputError("database " + path_ + ": the database is corrupt (PRAGMA quick_check: " + problems +
                     "); check it with: sqlite3 " + path_ + " \"PRAGMA integrity_check\"");
}

sqlite3_stmt* Database::Prepare(const char* sql) const {
  auto it = cache_->statements.find(sql);
  if (it == cache_->statements.end()) {
    sqlite3_stmt* stmt = nullptr;
    const int rc = sqlite3_prepare_v2(db_, sql, -1, &stmt, nullptr);
    if (rc != SQLITE_OK) {
      sqlite3_finalize(stmt);
      ThrowError(rc, std::string("preparing ") + sql);
    }
    it = cache_->statements.emplace(sql, stmt).first;
  }
  sqlite3_reset(it->second);
  sqlite3_clear_bindings(it->second);
  return it->second;
}

bool Database::Step(sqlite3_stmt* stmt) const {
  const int rc = sqlite3_step(stmt);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string sql = sqlite3_sql(stmt) != nullptr ? sqlite3_sql(stmt) : "";
  const bool write = sqlite3_stmt_readonly(stmt) == 0;
  try {
    ThrowError(rc, std::string(write ? "writing" : "reading") + " (" + sql.substr(0, 60) + ")");
  } catch (...) {
    sqlite3_reset(stmt);
    throw;
  }
}

void Database::StepDone(sqlite3_stmt* stmt) const {
  const bool row = Step(stmt);
  sqlite3_reset(stmt);
  PSFM_CHECK_MSG(!row, "statement returned a row: " << sqlite3_sql(stmt));
}

void Database::BeginTransaction() {
  Exec(transaction_depth_ == 0 ? std::string("BEGIN IMMEDIATE")
                               : "SAVEPOINT psfm_sp" + std::to_string(transaction_depth_));
  ++transaction_depth_;
}

void Database::CommitTransaction() {
  PSFM_CHECK(transaction_depth_ > 0);
  --transaction_depth_;
  Exec(transaction_depth_ == 0 ? std::string("COMMIT") : "RELEASE psfm_sp" + std::to_string(transaction_depth_));
}

void Database::RollbackTransaction() {
  PSFM_CHECK(transaction_depth_ > 0);
  --transaction_depth_;
  if (transaction_depth_ == 0) {
    Exec("ROLLBACK");
  } else {
    const std::string sp = "psfm_sp" + std::to_string(transaction_depth_);
    Exec("ROLLBACK TO " + sp + "; RELEASE " + sp);
  }
}

// ---------------------------------------------------------------------------------------------
// Cameras and images
// ---------------------------------------------------------------------------------------------

camera_t Database::WriteCamera(const Camera& camera, bool prior_focal_length) {
  std::string model;
  std::vector<double> params;
  CameraToColmap(camera, &model, &params);
  const bool new_id = camera.camera_id == kInvalidCameraId;
  sqlite3_stmt* stmt = Prepare(
      "INSERT INTO cameras(camera_id, model, width, height, params, prior_focal_length) VALUES(?, ?, ?, ?, ?, ?)");
  if (!new_id) sqlite3_bind_int64(stmt, 1, camera.camera_id);
  sqlite3_bind_int(stmt, 2, ColmapModelId(model));
  sqlite3_bind_int(stmt, 3, camera.width);
  sqlite3_bind_int(stmt, 4, camera.height);
  sqlite3_bind_blob(stmt, 5, params.data(), static_cast<int>(params.size() * sizeof(double)), SQLITE_TRANSIENT);
  sqlite3_bind_int(stmt, 6, prior_focal_length ? 1 : 0);
  StepDone(stmt);
  return new_id ? static_cast<camera_t>(sqlite3_last_insert_rowid(db_)) : camera.camera_id;
}

void Database::UpdateCamera(const Camera& camera) {
  std::string model;
  std::vector<double> params;
  CameraToColmap(camera, &model, &params);
  sqlite3_stmt* stmt = Prepare("UPDATE cameras SET model=?, width=?, height=?, params=? WHERE camera_id=?");
  sqlite3_bind_int(stmt, 1, ColmapModelId(model));
  sqlite3_bind_int(stmt, 2, camera.width);
  sqlite3_bind_int(stmt, 3, camera.height);
  sqlite3_bind_blob(stmt, 4, params.data(), static_cast<int>(params.size() * sizeof(double)), SQLITE_TRANSIENT);
  sqlite3_bind_int64(stmt, 5, camera.camera_id);
  StepDone(stmt);
}

Camera Database::CameraFromRow(sqlite3_stmt* stmt) const {
  const camera_t id = static_cast<camera_t>(sqlite3_column_int64(stmt, 0));
  const std::string model = ColmapModelName(sqlite3_column_int(stmt, 1));
  if (model.empty())
    throw InputError("database " + path_ + ": camera " + std::to_string(id) + " has unknown model id " +
                     std::to_string(sqlite3_column_int(stmt, 1)));
  try {
    return CameraFromColmap(id, model, sqlite3_column_int(stmt, 2), sqlite3_column_int(stmt, 3),
                            ColumnBlob<double>(stmt, 4));
  } catch (const InputError& e) {
    throw InputError("database " + path_ + ": " + e.what());
  }
}

std::vector<Camera> Database::ReadAllCameras() const {
  sqlite3_stmt* stmt = Prepare("SELECT camera_id, model, width, height, params FROM cameras ORDER BY camera_id");
  std::vector<Camera> cameras;
  while (Step(stmt)) cameras.push_back(CameraFromRow(stmt));
  sqlite3_reset(stmt);
  return cameras;
}

std::optional<Camera> Database::ReadCamera(camera_t camera_id) const {
  sqlite3_stmt* stmt = Prepare("SELECT camera_id, model, width, height, params FROM cameras WHERE camera_id=?");
  sqlite3_bind_int64(stmt, 1, camera_id);
  std::optional<Camera> camera;
  if (Step(stmt)) camera = CameraFromRow(stmt);
  sqlite3_reset(stmt);
  return camera;
}

bool Database::ReadCameraPriorFocalLength(camera_t camera_id) const {
  sqlite3_stmt* stmt = Prepare("SELECT prior_focal_length FROM cameras WHERE camera_id=?");
  sqlite3_bind_int64(stmt, 1, camera_id);
  const bool prior = Step(stmt) && sqlite3_column_int(stmt, 0) != 0;
  sqlite3_reset(stmt);
  return prior;
}

image_t Database::WriteImage(const ImageRecord& image) {
  const bool new_id = image.image_id == kInvalidImageId;
  sqlite3_stmt* stmt = Prepare(
      "INSERT INTO images(image_id, name, camera_id, prior_qw, prior_qx, prior_qy, prior_qz, prior_tx, prior_ty, "
      "prior_tz) VALUES(?, ?, ?, NULL, NULL, NULL, NULL, ?, ?, ?)");
  if (!new_id) sqlite3_bind_int64(stmt, 1, image.image_id);
  sqlite3_bind_text(stmt, 2, image.name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(stmt, 3, image.camera_id);
  for (int k = 0; k < 3; ++k) {
    if (std::isfinite(image.gps_prior[k])) sqlite3_bind_double(stmt, 4 + k, image.gps_prior[k]);
    else sqlite3_bind_null(stmt, 4 + k);
  }
  StepDone(stmt);
  return new_id ? static_cast<image_t>(sqlite3_last_insert_rowid(db_)) : image.image_id;
}

namespace {
ImageRecord ImageFromRow(sqlite3_stmt* stmt, const std::string& path) {
  ImageRecord image;
  image.image_id = static_cast<image_t>(sqlite3_column_int64(stmt, 0));
  const unsigned char* name = sqlite3_column_text(stmt, 1);  // NULL in a foreign schema without NOT NULL
  if (name == nullptr)
    throw InputError("database " + path + ": image " + std::to_string(image.image_id) + " has no name");
  image.name = reinterpret_cast<const char*>(name);
  image.camera_id = static_cast<camera_t>(sqlite3_column_int64(stmt, 2));
  for (int k = 0; k < 3; ++k)
    if (sqlite3_column_type(stmt, 3 + k) != SQLITE_NULL) image.gps_prior[k] = sqlite3_column_double(stmt, 3 + k);
  return image;
}
}  // namespace

std::vector<ImageRecord> Database::ReadAllImages() const {
  sqlite3_stmt* stmt =
      Prepare("SELECT image_id, name, camera_id, prior_tx, prior_ty, prior_tz FROM images ORDER BY image_id");
  std::vector<ImageRecord> images;
  while (Step(stmt)) images.push_back(ImageFromRow(stmt, path_));
  sqlite3_reset(stmt);
  return images;
}

std::optional<ImageRecord> Database::ReadImageByName(const std::string& name) const {
  sqlite3_stmt* stmt =
      Prepare("SELECT image_id, name, camera_id, prior_tx, prior_ty, prior_tz FROM images WHERE name=?");
  sqlite3_bind_text(stmt, 1, name.c_str(), -1, SQLITE_TRANSIENT);
  std::optional<ImageRecord> image;
  if (Step(stmt)) image = ImageFromRow(stmt, path_);
  sqlite3_reset(stmt);
  return image;
}

size_t Database::CountRows(const char* sql) const {
  sqlite3_stmt* stmt = Prepare(sql);
  size_t n = 0;
  if (Step(stmt)) n = static_cast<size_t>(sqlite3_column_int64(stmt, 0));
  sqlite3_reset(stmt);
  return n;
}

size_t Database::NumImages() const { return CountRows("SELECT COUNT(*) FROM images"); }
size_t Database::NumCameras() const { return CountRows("SELECT COUNT(*) FROM cameras"); }
size_t Database::NumMatchedPairs() const { return CountRows("SELECT COUNT(*) FROM matches"); }
size_t Database::NumVerifiedPairs() const { return CountRows("SELECT COUNT(*) FROM two_view_geometries WHERE rows > 0"); }

}  // namespace psfm
