// Tests of the psfm binary itself: every subcommand on small generated inputs, and every class of
// bad input (outputs that are not psfm's own, outputs under a regular file or in an unwritable
// place, missing or malformed inputs, bad option values): the exit code, that the message names
// the file or the flag, and that nothing that existed before was changed (checksums of every file
// of the inputs and of any pre-existing output, before and after).
//
// The shared inputs (a 20-image synthetic block, its map, a 6-image rendered survey) are generated
// once per psfm binary into <build>/cli_test_fixture and never written by the tests.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

namespace fs = std::filesystem;

// The binary under test: <build>/psfm, or $PSFM_CLI_BINARY (e.g. to run this suite against an older build).
const std::string kPsfm = std::getenv("PSFM_CLI_BINARY") != nullptr ? std::getenv("PSFM_CLI_BINARY")
                                                                     : std::string(PSFM_BINARY_DIR) + "/psfm";

struct Result {
  int code = -1;
  std::string output;  // stdout and stderr
};

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

Result Psfm(const std::vector<std::string>& args) {
  std::string cmd = ShellQuote(kPsfm) + " -q";
  for (const std::string& a : args) cmd += " " + ShellQuote(a);
  cmd += " 2>&1";
  Result r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) r.output.append(buf, n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteAll(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// Every entry under `root` (or `root` itself if it is a file) with a digest of its content.
std::map<std::string, std::string> Snapshot(const fs::path& root) {
  std::map<std::string, std::string> out;
  auto digest = [](const fs::path& p) {
    const std::string s = ReadAll(p);
    return std::to_string(s.size()) + ":" + std::to_string(std::hash<std::string>()(s));
  };
  if (!fs::exists(root)) return out;
  if (!fs::is_directory(root)) {
    out["."] = digest(root);
    return out;
  }
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string rel = fs::relative(e.path(), root).string();
    // SQLite's -wal/-shm files of a reader come and go while tests run in parallel (ctest -j); the
    // database file itself is compared.
    const std::string name = e.path().filename().string();
    if (name.size() > 4 && (name.compare(name.size() - 4, 4, "-wal") == 0 || name.compare(name.size() - 4, 4, "-shm") == 0))
      continue;
    out[rel] = e.is_directory() ? "dir" : digest(e.path());
  }
  return out;
}

// A fresh folder per test, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("psfm_cli_" + std::string(info ? info->name() : "x") + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// The shared inputs, generated once per binary (stamped with its size and mtime).
const fs::path& Fixture() {
  static const fs::path dir = [] {
    const fs::path d = fs::path(PSFM_BINARY_DIR) / "cli_test_fixture";
    struct stat st {};
    ::stat(kPsfm.c_str(), &st);
    const std::string stamp = std::to_string(st.st_size) + " " + std::to_string(st.st_mtime) + "\n";
    // One process generates, the others (ctest -j) wait for it; the lock is released at exit.
    const int lock = ::open((d.string() + ".lock").c_str(), O_CREAT | O_RDWR, 0644);
    if (lock >= 0) ::flock(lock, LOCK_EX);
    if (fs::exists(d / "stamp") && ReadAll(d / "stamp") == stamp) return d;
    const fs::path tmp = d.string() + ".tmp-" + std::to_string(::getpid());
    fs::remove_all(tmp);
    fs::create_directories(tmp);
    auto run = [](const std::vector<std::string>& args) {
      const Result r = Psfm(args);
      if (r.code != 0) ADD_FAILURE() << "fixture: psfm " << args[0] << " failed (" << r.code << "): " << r.output;
    };
    run({"synth-block", "--output", (tmp / "block").string(), "--images", "20", "--points-per-image", "300",
         "--seed", "3"});
    run({"map", "--database", (tmp / "block/database.db").string(), "--output", (tmp / "map").string()});
    run({"synth", "--output", (tmp / "survey").string(), "--images", "6", "--width", "320", "--height", "240",
         "--seed", "3"});
    WriteAll(tmp / "stamp", stamp);
    std::error_code ec;
    fs::remove_all(d, ec);
    fs::rename(tmp, d, ec);
    if (ec) ADD_FAILURE() << "cannot rename " << tmp << " to " << d << ": " << ec.message();
    return d;
  }();
  return dir;
}

std::string Db() { return (Fixture() / "block/database.db").string(); }
std::string Model() { return (Fixture() / "map/0").string(); }
std::string Truth() { return (Fixture() / "block/ground_truth").string(); }
std::string Survey() { return (Fixture() / "survey").string(); }

// Runs psfm, expects `code`, and that the output mentions every one of `mentions`; checks that
// none of `unchanged` changed.
void Expect(const std::vector<std::string>& args, int code, const std::vector<std::string>& mentions,
            const std::vector<std::string>& unchanged = {}) {
  std::vector<std::map<std::string, std::string>> before;
  std::vector<std::string> all = unchanged;
  all.push_back(Fixture().string());
  for (const std::string& p : all) before.push_back(Snapshot(p));
  const Result r = Psfm(args);
  std::string cmd = "psfm";
  for (const std::string& a : args) cmd += " " + a;
  EXPECT_EQ(r.code, code) << cmd << "\n" << r.output;
  for (const std::string& m : mentions) EXPECT_NE(r.output.find(m), std::string::npos) << cmd << ": no '" << m << "' in\n" << r.output;
  for (size_t i = 0; i < all.size(); ++i) EXPECT_EQ(Snapshot(all[i]), before[i]) << cmd << ": changed " << all[i];
}

// A project folder with the user's own files and a copy of the database.
std::string MakeProject(const TempDir& t) {
  const std::string proj = t / "proj";
  WriteAll(fs::path(proj) / "images/IMG_0001.JPG", "not really a jpeg, but the user's");
  WriteAll(fs::path(proj) / "notes.txt", "field notes\n");
  fs::copy_file(Db(), fs::path(proj) / "db.db");
  return proj;
}

// ---------------------------------------------------------------------------------------------
// Defect 1: outputs that are not psfm's own are refused, inputs are never touched.

TEST(cli, MapRefusesTheProjectFolderHoldingItsDatabase) {
  TempDir t;
  const std::string proj = MakeProject(t);
  Expect({"map", "--database", proj + "/db.db", "--output", proj}, 2, {proj}, {proj});
}

TEST(cli, MapRefusesARegularFileAsOutput) {
  TempDir t;
  WriteAll(t / "result", "a file of the user\n");
  Expect({"map", "--database", Db(), "--output", t / "result"}, 2, {t / "result"}, {t / "result"});
}

TEST(cli, MapRefusesAForeignFolderAndTheDatabaseAsOutput) {
  TempDir t;
  WriteAll(t / "out/keep.txt", "keep\n");
  Expect({"map", "--database", Db(), "--output", t / "out"}, 2, {t / "out"}, {t / "out"});
  Expect({"map", "--database", Db(), "--output", Db()}, 2, {Db()});
  Expect({"map", "--database", Db(), "--output", (Fixture() / "block").string()}, 2, {"block"});
}

TEST(cli, MapReplacesItsOwnOutputButNotFilesAddedToIt) {
  TempDir t;
  Expect({"map", "--database", Db(), "--output", t / "out", "--single-model"}, 0, {});
  ASSERT_TRUE(fs::exists(t / "out/0/cameras.bin"));
  Expect({"map", "--database", Db(), "--output", t / "out"}, 0, {});  // own output: replaced
  ASSERT_TRUE(fs::exists(t / "out/0/cameras.bin"));
  WriteAll(t / "out/mine.txt", "added by the user\n");
  Expect({"map", "--database", Db(), "--output", t / "out"}, 2, {"mine.txt"}, {t / "out"});
}

TEST(cli, MapRefusesAnotherCommandsOutput) {
  TempDir t;
  Expect({"graph", "--database", Db(), "--output", t / "g"}, 0, {});
  Expect({"map", "--database", Db(), "--output", t / "g"}, 2, {t / "g"}, {t / "g"});
}

TEST(cli, GraphRefusesForeignOutputsAndAcceptsItsOwn) {
  TempDir t;
  WriteAll(t / "out/keep.txt", "keep\n");
  WriteAll(t / "file", "x\n");
  Expect({"graph", "--database", Db(), "--output", t / "out"}, 2, {t / "out"}, {t / "out"});
  Expect({"graph", "--database", Db(), "--output", t / "file"}, 2, {t / "file"}, {t / "file"});
  Expect({"graph", "--database", Db(), "--output", t / "g"}, 0, {});
  EXPECT_TRUE(fs::exists(t / "g/wcds.json"));
  Expect({"graph", "--database", Db(), "--output", t / "g"}, 0, {});
}

TEST(cli, SynthAndSynthBlockRefuseForeignFolders) {
  TempDir t;
  WriteAll(t / "out/keep.txt", "keep\n");
  Expect({"synth", "--output", t / "out", "--images", "4", "--width", "160", "--height", "120", "--overwrite"}, 2,
         {t / "out"}, {t / "out"});
  Expect({"synth-block", "--output", t / "out", "--images", "20", "--overwrite"}, 2, {t / "out"}, {t / "out"});
  WriteAll(t / "db/database.db", "not a database of psfm\n");
  Expect({"synth-block", "--output", t / "db", "--images", "20", "--overwrite"}, 2, {t / "db"}, {t / "db"});
}

TEST(cli, SynthBlockAndSynthReplaceTheirOwnOutput) {
  TempDir t;
  const std::vector<std::string> block = {"synth-block", "--output", t / "b", "--images", "20", "--points-per-image", "200"};
  Expect(block, 0, {});
  Expect(block, 0, {});
  const std::vector<std::string> synth = {"synth", "--output", t / "s", "--images", "4", "--width", "160", "--height", "120"};
  Expect(synth, 0, {});
  Expect(synth, 0, {});
  EXPECT_TRUE(fs::exists(t / "s/cameras.txt"));
}

TEST(cli, FileOutputsAreRefusedUnlessPsfmWroteThem) {
  TempDir t;
  WriteAll(t / "user.txt", "the user's pair list\n");
  Expect({"pairs", "--database", Db(), "--method", "exhaustive", "--output", t / "user.txt"}, 2, {t / "user.txt"},
         {t / "user.txt"});
  Expect({"pairs", "--database", Db(), "--method", "exhaustive", "--output", Db()}, 2, {Db()});
  Expect({"pairs", "--database", Db(), "--method", "exhaustive", "--output", t / "pairs.txt"}, 0, {});
  Expect({"pairs", "--database", Db(), "--method", "sequential", "--output", t / "pairs.txt"}, 0, {});
  Expect({"vocab-train", "--database", Db(), "--output", t / "user.txt", "--depth", "2", "--branching", "4"}, 2,
         {t / "user.txt"}, {t / "user.txt"});
  Expect({"vocab-train", "--database", Db(), "--output", Db(), "--depth", "2"}, 2, {Db()});
  Expect({"compare", "--model", Model(), "--ground-truth", Truth(), "--output", t / "user.txt"}, 2, {t / "user.txt"},
         {t / "user.txt"});
  Expect({"compare", "--model", Model(), "--output", (fs::path(Model()) / "cameras.bin").string()}, 2, {"cameras.bin"});
}

TEST(cli, DatabasesThatAreNotSqliteAreNotWritten) {
  TempDir t;
  WriteAll(t / "notes.db", "my notes, not a database\n");
  Expect({"extract", "--images", Survey() + "/images", "--database", t / "notes.db"}, 2, {t / "notes.db"},
         {t / "notes.db"});
  Expect({"match", "--database", t / "notes.db"}, 2, {t / "notes.db"}, {t / "notes.db"});
  Expect({"extract", "--images", Survey() + "/images", "--database", Survey() + "/images"}, 2, {"--database"});
}

TEST(cli, GeorefAndReconstructAndReportRefuseForeignOutputs) {
  TempDir t;
  WriteAll(t / "out/keep.txt", "keep\n");
  const std::string gcps = Survey() + "/gcp_list.txt";
  Expect({"georef", "--model", Model(), "--database", Db(), "--output", t / "out"}, 2, {t / "out"}, {t / "out"});
  Expect({"georef", "--model", Model(), "--database", Db(), "--output", Model()}, 2, {Model()});
  Expect({"reconstruct", "--database", Db(), "--output", t / "out"}, 2, {t / "out"}, {t / "out"});
  const std::string proj = MakeProject(t);
  Expect({"reconstruct", "--database", proj + "/db.db", "--output", proj}, 2, {proj}, {proj});
  WriteAll(t / "rep/report.json", "{}\n");
  WriteAll(t / "rep/report.html", "<html>the user's own report</html>\n");
  Expect({"report", "--output", t / "rep"}, 2, {"report.html"}, {t / "rep"});
}

// ---------------------------------------------------------------------------------------------
// Defect 4: outputs under a regular file or in an unwritable place: exit 2 naming the path, up front.

TEST(cli, OutputsUnderARegularFileAreBadInput) {
  TempDir t;
  WriteAll(t / "file", "x\n");
  const std::string under = t / "file/sub";
  const std::vector<std::vector<std::string>> cases = {
      {"map", "--database", Db(), "--output", under},
      {"graph", "--database", Db(), "--output", under},
      {"compare", "--model", Model(), "--ground-truth", Truth(), "--output", under + "/c.json"},
      {"compare", "--model", Model(), "--output", under + "/c.json"},
      {"synth-block", "--output", under, "--images", "20"},
      {"synth", "--output", under, "--images", "4"},
      {"pairs", "--database", Db(), "--method", "exhaustive", "--output", under},
      {"vocab-train", "--database", Db(), "--output", under},
      {"georef", "--model", Model(), "--database", Db(), "--output", under},
      {"reconstruct", "--database", Db(), "--output", under},
      {"extract", "--images", Survey() + "/images", "--database", under + "/db.db"},
  };
  for (const auto& args : cases) Expect(args, 2, {t / "file"}, {t.path().string()});
}

TEST(cli, OutputsInAnUnwritablePlaceAreBadInput) {
  // /proc refuses new files even to root, for whom permission bits do not count.
  const std::string nowhere = "/proc/psfm_cli_test/out";
  Expect({"map", "--database", Db(), "--output", nowhere}, 2, {"/proc"});
  Expect({"graph", "--database", Db(), "--output", nowhere}, 2, {"/proc"});
  Expect({"synth-block", "--output", nowhere, "--images", "20"}, 2, {"/proc"});
  Expect({"compare", "--model", Model(), "--output", nowhere + ".json"}, 2, {"/proc"});
  Expect({"pairs", "--database", Db(), "--method", "exhaustive", "--output", "/proc/pairs.txt"}, 2, {"/proc"});
}

// ---------------------------------------------------------------------------------------------
// Defect 5: every input is validated before the first stage.

TEST(cli, MissingInputsAreNamedBeforeAnyWork) {
  TempDir t;
  const std::string none = t / "does-not-exist";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"map", "--database", none, "--output", t / "o"}, "--database"},
      {{"map", "--database", Db(), "--images", none, "--output", t / "o"}, "--images"},
      {{"map", "--database", Db(), "--image-list", none, "--output", t / "o"}, "--image-list"},
      {{"reconstruct", "--database", Db(), "--gcps", none, "--output", t / "o"}, "--gcps"},
      {{"reconstruct", "--database", Db(), "--gcps", Survey() + "/gcp_list.txt", "--control", none, "--output",
        t / "o"}, "--control"},
      {{"reconstruct", "--images", none, "--output", t / "o"}, "--images"},
      {{"reconstruct", "--database", none, "--output", t / "o"}, "--database"},
      {{"reconstruct", "--images", Survey() + "/images", "--camera", none, "--output", t / "o"}, "--camera"},
      {{"reconstruct", "--job", none}, "--job"},
      {{"graph", "--database", none, "--output", t / "o"}, "--database"},
      {{"compare", "--model", none}, "--model"},
      {{"compare", "--model", Model(), "--ground-truth", none}, "--ground-truth"},
      {{"georef", "--model", none, "--database", Db(), "--output", t / "o"}, "--model"},
      {{"georef", "--model", Model(), "--gcps", none, "--output", t / "o"}, "--gcps"},
      {{"georef", "--model", Model(), "--gcps", Survey() + "/gcp_list.txt", "--control", none, "--output", t / "o"},
       "--control"},
      {{"match", "--database", none}, "--database"},
      {{"match", "--database", Db(), "--pairs", none}, "--pairs"},
      {{"pairs", "--database", none, "--output", t / "p.txt"}, "--database"},
      {{"pairs", "--database", Db(), "--vocab-tree", none, "--output", t / "p.txt"}, "--vocab-tree"},
      {{"vocab-train", "--database", none, "--output", t / "v.bin"}, "--database"},
      {{"extract", "--images", none, "--database", t / "d.db"}, "--images"},
      {{"extract", "--images", Survey() + "/images", "--camera", none, "--database", t / "d.db"}, "--camera"},
      {{"database", "--database", none}, "--database"},
      {{"report", "--output", none}, "--output"},
  };
  for (const auto& [args, flag] : cases) {
    Expect(args, 2, {flag, none}, {t.path().string()});
    EXPECT_FALSE(fs::exists(t / "o")) << args[0] << " created its output before failing";
  }
}

TEST(cli, MalformedGcpFileFailsBeforeTheReconstruction) {
  TempDir t;
  WriteAll(t / "gcps.txt", "EPSG:32632\n1.0 2.0 not-a-number IMG.jpg 3 4 G1\n");
  Expect({"reconstruct", "--database", Db(), "--gcps", t / "gcps.txt", "--output", t / "o"}, 2, {t / "gcps.txt"},
         {t / "gcps.txt"});
  EXPECT_FALSE(fs::exists(t / "o"));
  Expect({"georef", "--model", Model(), "--gcps", t / "gcps.txt", "--output", t / "o"}, 2, {t / "gcps.txt"});
}

// ---------------------------------------------------------------------------------------------
// Defect 7: messages in the user's words.

TEST(cli, OptionErrorsNameTheFlag) {
  TempDir t;
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"extract", "--images", Survey() + "/images", "--database", t / "d.db", "--max-features", "0"}, "--max-features"},
      {{"match", "--database", Db(), "--ratio", "2"}, "--ratio"},
      {{"map", "--database", Db(), "--output", t / "o", "--init-min-tri-angle", "-1"}, "--init-min-tri-angle"},
      {{"graph", "--database", Db(), "--output", t / "o", "--edge-weight-ratio", "3"}, "--edge-weight-ratio"},
      {{"synth-block", "--output", t / "o", "--outlier-ratio", "5"}, "--outlier-ratio"},
      {{"reconstruct", "--database", Db(), "--output", t / "o", "--cluster-size", "0"}, "--cluster-size"},
      {{"vocab-train", "--database", Db(), "--output", t / "v.bin", "--branching", "1"}, "--branching"},
      {{"map", "--database", Db(), "--output", t / "o", "--threads", "-3"}, "--threads"},
      // Flags registered from FieldFlag tables (tools/field_flags.h).
      {{"map", "--database", Db(), "--output", t / "o", "--min-num-matches", "0"}, "--min-num-matches"},
      {{"map", "--database", Db(), "--output", t / "o", "--local-ba-images", "0"}, "--local-ba-images"},
      {{"reconstruct", "--database", Db(), "--output", t / "o", "--merge-max-error", "0"}, "--merge-max-error"},
      {{"extract", "--images", Survey() + "/images", "--database", t / "d.db", "--max-image-size", "8"}, "--max-image-size"},
      {{"graph", "--database", Db(), "--output", t / "o", "--min-inliers", "0"}, "--min-inliers"},
      {{"graph", "--database", Db(), "--output", t / "o", "--vertex-weight-ratio", "2"}, "--vertex-weight-ratio"},
      {{"graph", "--database", Db(), "--output", t / "o", "--cluster-size", "0"}, "--cluster-size"},
      {{"pairs", "--database", Db(), "--output", t / "o", "--top-k", "0"}, "--top-k"},
      {{"pairs", "--database", Db(), "--output", t / "o", "--score-ratio", "2"}, "--score-ratio"},
      {{"pairs", "--database", Db(), "--output", t / "o", "--num-features", "0"}, "--num-features"},
      {{"pairs", "--database", Db(), "--output", t / "o", "--max-descriptors", "0"}, "--max-descriptors"},
      {{"pairs", "--database", Db(), "--output", t / "o", "--method", "gps", "--gps-neighbors", "0"}, "--gps-neighbors"},
      {{"pairs", "--database", Db(), "--output", t / "o", "--method", "both", "--gps-radius-ratio", "-1"},
       "--gps-radius-ratio"},
      {{"vocab-train", "--database", Db(), "--output", t / "v.bin", "--depth", "10"}, "--branching ^ --depth"},
      {{"vocab-train", "--database", Db(), "--output", t / "v.bin", "--max-iterations", "0"}, "--max-iterations"},
      {{"reconstruct", "--database", Db(), "--output", t / "o", "--min-top-k", "0"}, "--min-top-k"},
      {{"reconstruct", "--database", Db(), "--output", t / "o", "--edge-weight-ratio", "-1"}, "--edge-weight-ratio"},
      {{"reconstruct", "--database", Db(), "--output", t / "o", "--gps-neighbors", "0"}, "--gps-neighbors"},
      {{"reconstruct", "--database", Db(), "--output", t / "o", "--gps-prior-sigma", "-1"}, "--gps-prior-sigma"},
  };
  for (const auto& [args, flag] : cases) {
    const Result r = Psfm(args);
    EXPECT_EQ(r.code, 2) << args[0] << " " << flag << "\n" << r.output;
    EXPECT_NE(r.output.find(flag), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("Options."), std::string::npos) << "internal field named: " << r.output;
    EXPECT_FALSE(fs::exists(t / "o"));
  }
}

TEST(cli, VersionUnknownCommandAndMissingRequiredOption) {
  Result r = Psfm({"--version"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("psfm "), std::string::npos) << r.output;
  r = Psfm({"bogus"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown command 'bogus'"), std::string::npos) << r.output;
  for (const char* c : {"map", "reconstruct", "synth-block", "vocab-train"})
    EXPECT_NE(r.output.find(c), std::string::npos) << r.output;
  r = Psfm({});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("reconstruct"), std::string::npos) << r.output;
  r = Psfm({"map", "--database", Db()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--output"), std::string::npos) << r.output;
  r = Psfm({"map", "--database", Db(), "--output", "x", "--no-such-flag"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--no-such-flag"), std::string::npos) << r.output;
  r = Psfm({"reconstruct", "--database", Db()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--output"), std::string::npos) << r.output;
}

// Every command's --help lists the same flags, value types and defaults, in the same order, as
// tests/tools/help_flags.txt (written from the binary before the flags moved to FieldFlag
// tables): the start of each option line, "<names>[ TYPE[=default]][ REQUIRED]".
TEST(cli, HelpListsTheSameFlagsAndDefaults) {
  std::map<std::string, std::vector<std::string>> expected;
  std::istringstream file(ReadAll(fs::path(PSFM_SOURCE_DIR) / "tests/tools/help_flags.txt"));
  for (std::string line; std::getline(file, line);) {
    const size_t colon = line.find(": ");
    if (line.empty() || line[0] == '#' || colon == std::string::npos) continue;
    expected[line.substr(0, colon)].push_back(line.substr(colon + 2));
  }
  ASSERT_EQ(expected.size(), 13u);
  const std::regex head(R"(^(\S+)(?: ([A-Z]+(?:[:=]\S*)?)(?=\s|$))?(?: (REQUIRED)(?=\s|$))?)");
  for (const auto& [command, flags] : expected) {
    const Result r = Psfm({command, "--help"});
    ASSERT_EQ(r.code, 0) << command;
    std::vector<std::string> listed;
    std::istringstream lines(r.output);
    for (std::string line; std::getline(lines, line);) {
      std::smatch m;
      if (line.rfind("  -", 0) != 0 || !std::regex_search(line.cbegin() + 2, line.cend(), m, head)) continue;
      std::string text;
      for (size_t g = 1; g < m.size(); ++g)
        if (m[g].matched) text += (text.empty() ? "" : " ") + m[g].str();
      listed.push_back(text);
    }
    EXPECT_EQ(listed, flags) << command;
  }
}

TEST(cli, HelpShowsDefaultsRequiredOptionsAndOneThreadsConvention) {
  for (const char* c : {"compare", "database", "extract", "georef", "graph", "map", "match", "pairs", "reconstruct",
                        "report", "synth", "synth-block", "vocab-train"}) {
    const Result r = Psfm({c, "--help"});
    EXPECT_EQ(r.code, 0) << c;
    std::istringstream lines(r.output);
    std::string line;
    bool in_options = false;
    while (std::getline(lines, line)) {
      if (line.rfind("Options:", 0) == 0) in_options = true;
      if (!in_options || line.find("  --") != 0 || line.find("--help") != std::string::npos) continue;
      // A value option shows its default, says it is required, or says what leaving it out means.
      const bool takes_value = line.find(" TEXT") != std::string::npos || line.find(" INT") != std::string::npos ||
                               line.find(" FLOAT") != std::string::npos || line.find(" UINT") != std::string::npos;
      if (takes_value) {
        EXPECT_TRUE(std::regex_search(line, std::regex("(TEXT|INT|FLOAT|UINT)(:[^ =]+)?=")) ||
                    line.find("REQUIRED") != std::string::npos ||
                    line.find("(required") != std::string::npos || line.find("none: ") != std::string::npos)
            << c << ": no default shown: " << line;
      }
      if (line.find("--threads") != std::string::npos) {
        EXPECT_NE(r.output.find("0 = all cores"), std::string::npos) << c << ": " << line;
      }
    }
  }
  const Result synth = Psfm({"synth", "--help"}), block = Psfm({"synth-block", "--help"});
  for (const char* f : {"--height-m", "--forward-overlap", "--side-overlap", "--num-gcps", "--num-control"})
    EXPECT_NE(synth.output.find(f), std::string::npos) << f << " missing in synth --help";
  for (const char* f : {"--height-m", "--forward-overlap", "--side-overlap"})
    EXPECT_NE(block.output.find(f), std::string::npos) << f << " missing in synth-block --help";
}

// ---------------------------------------------------------------------------------------------
// Every subcommand on good input (exit 0, the fixture unchanged).

TEST(cli, EverySubcommandRunsOnSmallInputs) {
  TempDir t;
  Expect({"database", "--database", Db(), "--info"}, 0, {"images: 20"});
  Expect({"compare", "--model", Model(), "--ground-truth", Truth(), "--output", t / "cmp.json"}, 0, {});
  Expect({"compare", "--model", Model(), "--ground-truth", Truth(), "--output", t / "cmp.json"}, 0, {});
  Expect({"compare", "--model", Model(), "--output", t / "stats.json"}, 0, {});
  Expect({"vocab-train", "--database", Db(), "--output", t / "tree.bin", "--depth", "2", "--branching", "8"}, 0, {});
  Expect({"vocab-train", "--database", Db(), "--output", t / "tree.bin", "--depth", "2", "--branching", "8"}, 0, {});
  Expect({"pairs", "--database", Db(), "--vocab-tree", t / "tree.bin", "--top-k", "5", "--output", t / "pairs.txt"}, 0,
         {});
  fs::copy_file(Db(), t / "work.db");
  Expect({"match", "--database", t / "work.db", "--pairs", t / "pairs.txt"}, 0, {});
  Expect({"georef", "--model", Model(), "--database", Db(), "--output", t / "geo"}, 1, {});  // no GPS in a block
  Expect({"reconstruct", "--database", Db(), "--output", t / "rec", "--cluster-size", "12"}, 0, {});
  ASSERT_TRUE(fs::exists(t / "rec/sparse/cameras.bin"));
  Expect({"report", "--output", t / "rec"}, 0, {});
  Expect({"report", "--output", t / "rec"}, 0, {});
  Expect({"reconstruct", "--database", Db(), "--output", t / "rec", "--cluster-size", "12"}, 0, {"reused"});
  Expect({"extract", "--images", Survey() + "/images", "--camera", Survey() + "/cameras.txt", "--database",
          t / "survey.db", "--max-features", "500"}, 0, {});
  Expect({"extract", "--images", Survey() + "/images", "--database", t / "survey.db"}, 0, {});
}

}  // namespace
