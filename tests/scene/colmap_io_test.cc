#include "scene/colmap_io.h"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "core/check.h"
#include "core/random.h"

namespace psfm {
namespace {
namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("psfm_colmap_io_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

double Awkward(Rng* rng) {
  const double v = static_cast<double>((*rng)() >> 11) / 9007199254740992.0;
  return (v - 0.3) * 1234.567 / 3.0;
}

// A model with all three exact camera mappings, odd doubles and an unregistered image.
Reconstruction MakeModel() {
  Reconstruction rec;
  Camera pinhole = Camera::Pinhole(1, 1600, 1200, 1400.125, 1399.5, 800.25, 600.75);
  Camera opencv = pinhole;
  opencv.camera_id = 2;
  opencv.params[kK1] = -0.05;
  opencv.params[kK2] = 0.02;
  opencv.params[kP1] = 1e-4;
  opencv.params[kP2] = -1.0 / 3.0;
  Camera full = opencv;
  full.camera_id = 7;
  full.params[kK3] = 1e-300;
  for (const Camera& c : {pinhole, opencv, full}) rec.cameras[c.camera_id] = c;
  Rng rng = MakeRng(3);
  const camera_t cam_ids[] = {1, 2, 7};
  for (image_t id = 1; id <= 5; ++id) {
    Image im;
    im.image_id = id * 3;
    im.camera_id = cam_ids[id % 3];
    im.name = "dir/img_" + std::to_string(id) + ".jpg";
    im.registered = true;
    im.cam_from_world.rotation =
        Eigen::Quaterniond(Eigen::AngleAxisd(Awkward(&rng), Eigen::Vector3d(1, Awkward(&rng), 2).normalized()));
    im.cam_from_world.translation = Eigen::Vector3d(Awkward(&rng), -0.0, 1e-17);
    im.points2D.resize(id == 5 ? 0 : 40);
    for (auto& p : im.points2D) p.xy = Eigen::Vector2d(Awkward(&rng), 0.1);
    rec.images[im.image_id] = im;
  }
  for (int k = 0; k < 30; ++k) {
    std::vector<TrackElement> track;
    for (image_t id = 1; id <= 4; ++id)
      if ((k + id) % 3 != 0) track.push_back({id * 3, static_cast<point2D_t>(k)});
    const point3D_t pid = AddPoint3D(&rec, Eigen::Vector3d(Awkward(&rng), Awkward(&rng), 1.0 / 7.0), track);
    rec.points3D[pid].color << k, 255, 0;
    rec.points3D[pid].error = Awkward(&rng) * 1e-3;
  }
  return rec;
}

void ExpectBitEqual(double a, double b, const char* what) {
  EXPECT_EQ(std::memcmp(&a, &b, sizeof(double)), 0) << what << ": " << a << " vs " << b;
}

// Every reference inside the model resolves: image -> camera, observation -> point whose track
// holds it, track element -> image and observation that point back.
void ExpectConsistent(const Reconstruction& rec) {
  for (const auto& [id, im] : rec.images) {
    EXPECT_TRUE(rec.cameras.count(im.camera_id)) << "image " << id;
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      const point3D_t pid = im.points2D[k].point3D_id;
      if (pid == kInvalidPoint3DId) continue;
      auto it = rec.points3D.find(pid);
      ASSERT_NE(it, rec.points3D.end()) << "image " << id << " observation " << k << " -> missing point " << pid;
      bool found = false;
      for (const TrackElement& el : it->second.track) found |= el.image_id == id && el.point2D_idx == k;
      EXPECT_TRUE(found) << "point " << pid << " does not list image " << id << " observation " << k;
    }
  }
  for (const auto& [pid, p] : rec.points3D) {
    for (const TrackElement& el : p.track) {
      auto it = rec.images.find(el.image_id);
      ASSERT_NE(it, rec.images.end()) << "point " << pid << " -> missing image " << el.image_id;
      ASSERT_LT(el.point2D_idx, it->second.points2D.size()) << "point " << pid;
      EXPECT_EQ(it->second.points2D[el.point2D_idx].point3D_id, pid) << "point " << pid;
    }
  }
}

void ExpectSameModel(const Reconstruction& a, const Reconstruction& b) {
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (const auto& [id, c] : a.cameras) {
    const Camera& d = b.cameras.at(id);
    EXPECT_EQ(c.width, d.width);
    EXPECT_EQ(c.height, d.height);
    for (int k = 0; k < kNumBrownParams; ++k) ExpectBitEqual(c.params[k], d.params[k], "camera param");
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (const auto& [id, im] : a.images) {
    const Image& o = b.images.at(id);
    EXPECT_EQ(im.name, o.name);
    EXPECT_EQ(im.camera_id, o.camera_id);
    EXPECT_EQ(im.registered, o.registered);
    ExpectBitEqual(im.cam_from_world.rotation.w(), o.cam_from_world.rotation.w(), "qw");
    ExpectBitEqual(im.cam_from_world.rotation.x(), o.cam_from_world.rotation.x(), "qx");
    ExpectBitEqual(im.cam_from_world.rotation.y(), o.cam_from_world.rotation.y(), "qy");
    ExpectBitEqual(im.cam_from_world.rotation.z(), o.cam_from_world.rotation.z(), "qz");
    for (int k = 0; k < 3; ++k) ExpectBitEqual(im.cam_from_world.translation[k], o.cam_from_world.translation[k], "t");
    ASSERT_EQ(im.points2D.size(), o.points2D.size());
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      ExpectBitEqual(im.points2D[k].xy.x(), o.points2D[k].xy.x(), "x");
      ExpectBitEqual(im.points2D[k].xy.y(), o.points2D[k].xy.y(), "y");
      EXPECT_EQ(im.points2D[k].point3D_id, o.points2D[k].point3D_id);
    }
  }
  ASSERT_EQ(a.points3D.size(), b.points3D.size());
  for (const auto& [id, p] : a.points3D) {
    const Point3D& q = b.points3D.at(id);
    for (int k = 0; k < 3; ++k) ExpectBitEqual(p.xyz[k], q.xyz[k], "xyz");
    EXPECT_EQ(p.color, q.color);
    ExpectBitEqual(p.error, q.error, "error");
    EXPECT_EQ(p.track, q.track);
  }
}

TEST(ColmapIo, TextRoundTripIsExact) {
  const fs::path dir = FreshDir("text");
  const Reconstruction rec = MakeModel();
  WriteColmapModel(rec, dir.string(), ColmapFormat::kText);
  EXPECT_TRUE(fs::exists(dir / "images.txt"));
  EXPECT_FALSE(fs::exists(dir / "images.bin"));
  const Reconstruction back = ReadColmapModel(dir.string());
  ExpectSameModel(rec, back);
  EXPECT_EQ(back.next_point3D_id, 31u);
  // Second generation is byte-identical.
  const fs::path dir2 = FreshDir("text2");
  WriteColmapModel(back, dir2.string(), ColmapFormat::kText);
  for (const char* f : {"cameras.txt", "images.txt", "points3D.txt"}) {
    std::ifstream a(dir / f), b(dir2 / f);
    std::stringstream sa, sb;
    sa << a.rdbuf();
    sb << b.rdbuf();
    EXPECT_EQ(sa.str(), sb.str()) << f;
  }
}

TEST(ColmapIo, BinaryRoundTripIsExact) {
  const fs::path dir = FreshDir("bin");
  const Reconstruction rec = MakeModel();
  WriteColmapModel(rec, dir.string(), ColmapFormat::kBoth);
  ExpectSameModel(rec, ReadColmapModelBinary(dir.string()));
  ExpectSameModel(rec, ReadColmapModelText(dir.string()));
  ExpectSameModel(rec, ReadColmapModel(dir.string()));  // prefers .bin
  // No temporary directories are left behind.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_FALSE(e.is_directory()) << e.path();
}

TEST(ColmapIo, BinaryLayoutMatchesColmap) {
  const fs::path dir = FreshDir("layout");
  Reconstruction rec;
  rec.cameras[1] = Camera::Pinhole(1, 640, 480, 500, 501, 320, 240);
  Image im;
  im.image_id = 4;
  im.camera_id = 1;
  im.name = "a.png";
  im.registered = true;
  im.points2D.resize(2);
  rec.images[4] = im;
  AddPoint3D(&rec, Eigen::Vector3d(1, 2, 3), {{4, 1}});
  WriteColmapModel(rec, dir.string(), ColmapFormat::kBinary);
  // cameras.bin: u64 count + (u32 id, i32 model, u64 w, u64 h, 4 doubles) for PINHOLE.
  EXPECT_EQ(fs::file_size(dir / "cameras.bin"), 8u + 4 + 4 + 8 + 8 + 4 * 8);
  // images.bin: u64 count + u32 id + 7 doubles + u32 camera + "a.png\0" + u64 n + n * (2 doubles + u64).
  EXPECT_EQ(fs::file_size(dir / "images.bin"), 8u + 4 + 56 + 4 + 6 + 8 + 2 * 24);
  // points3D.bin: u64 count + u64 id + 3 doubles + 3 bytes + double + u64 len + len * 8.
  EXPECT_EQ(fs::file_size(dir / "points3D.bin"), 8u + 8 + 24 + 3 + 8 + 8 + 8);
  std::ifstream in(dir / "cameras.bin", std::ios::binary);
  char buf[16];
  in.read(buf, 16);
  uint64_t count;
  uint32_t id;
  int32_t model;
  std::memcpy(&count, buf, 8);
  std::memcpy(&id, buf + 8, 4);
  std::memcpy(&model, buf + 12, 4);
  EXPECT_EQ(count, 1u);
  EXPECT_EQ(id, 1u);
  EXPECT_EQ(model, 1);  // PINHOLE
  // images.txt marks unobserved keypoints with -1.
  WriteColmapModel(rec, dir.string(), ColmapFormat::kText);
  std::ifstream txt(dir / "images.txt");
  std::string line, last;
  while (std::getline(txt, line)) last = line;
  EXPECT_EQ(last, "0 0 -1 0 0 1");
}

TEST(ColmapIo, UnregisteredImagesAreNotWritten) {
  const fs::path dir = FreshDir("unreg");
  Reconstruction rec = MakeModel();
  rec.images.at(15).registered = false;  // the image without points
  WriteColmapModel(rec, dir.string(), ColmapFormat::kBinary);
  const Reconstruction back = ReadColmapModel(dir.string());
  EXPECT_EQ(back.images.size(), rec.images.size() - 1);
  EXPECT_FALSE(back.images.count(15));
}

// Writes a valid text model, replaces one line of one file, and returns the read error.
std::string TextError(const std::string& file, int data_line, const std::string& replacement, int* line_no) {
  const fs::path dir = FreshDir("bad_" + file + std::to_string(data_line));
  WriteColmapModel(MakeModel(), dir.string(), ColmapFormat::kText);
  std::ifstream in(dir / file);
  std::vector<std::string> lines;
  std::string l;
  while (std::getline(in, l)) lines.push_back(l);
  in.close();
  int seen = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].empty() || lines[i][0] == '#') continue;
    if (seen++ == data_line) {
      lines[i] = replacement;
      *line_no = static_cast<int>(i + 1);
      break;
    }
  }
  std::ofstream out(dir / file);
  for (const auto& s : lines) out << s << "\n";
  out.close();
  try {
    ReadColmapModel(dir.string());
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ColmapIo, MalformedTextNamesFileAndLine) {
  struct Case {
    std::string file;
    int data_line;
    std::string text;
  };
  const Case cases[] = {
      {"cameras.txt", 1, "2 OPENCV 1600 1200 1 2 3"},            // too few params
      {"cameras.txt", 0, "1 FISHEYE_FOO 1600 1200 1 2 3"},       // unknown model
      {"cameras.txt", 2, "x PINHOLE 1 1 1 1 1 1"},               // bad id
      {"images.txt", 0, "3 1 0 0 0 0 0 0 1"},                    // missing name
      {"images.txt", 2, "6 1 0 0 0 0 0 abc 1 n.jpg"},            // bad number
      {"images.txt", 3, "1 2 3 4"},                              // points2D not triples
      {"images.txt", 0, "3 1 0 0 0 0 0 0 99 n.jpg"},             // unknown camera
      {"points3D.txt", 4, "5 1 2 3 255 0 0 0.5 3 999"},          // index out of range
      {"points3D.txt", 0, "1 1 2 3 300 0 0 0.5"},                // colour out of range
      {"points3D.txt", 1, "2 1 2"},                              // too short
  };
  for (const Case& c : cases) {
    int line = -1;
    const std::string err = TextError(c.file, c.data_line, c.text, &line);
    EXPECT_NE(err.find(c.file + ":" + std::to_string(line) + ":"), std::string::npos) << c.text << " -> " << err;
  }
}

TEST(ColmapIo, MalformedBinaryNamesFileAndRecord) {
  const fs::path dir = FreshDir("badbin");
  WriteColmapModel(MakeModel(), dir.string(), ColmapFormat::kBinary);
  // Truncate points3D.bin in the middle of a record.
  const auto size = fs::file_size(dir / "points3D.bin");
  fs::resize_file(dir / "points3D.bin", size - 5);
  try {
    ReadColmapModel(dir.string());
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("points3D.bin"), std::string::npos) << msg;
    EXPECT_NE(msg.find("point 29"), std::string::npos) << msg;
  }
  // A huge count is rejected without allocating.
  std::string bytes(8, '\xff');
  std::ofstream(dir / "images.bin", std::ios::binary).write(bytes.data(), 8);
  try {
    ReadColmapModel(dir.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("images.bin"), std::string::npos) << e.what();
  }
  // Garbage everywhere: still an InputError, never a crash.
  Rng rng = MakeRng(9);
  int num_read = 0, num_rejected = 0;
  for (int trial = 0; trial < 50; ++trial) {
    WriteColmapModel(MakeModel(), dir.string(), ColmapFormat::kBinary);
    const fs::path f = dir / (trial % 3 == 0 ? "cameras.bin" : trial % 3 == 1 ? "images.bin" : "points3D.bin");
    std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
    const auto n = fs::file_size(f);
    for (int k = 0; k < 4; ++k) {
      io.seekp(static_cast<std::streamoff>(rng() % n));
      const char c = static_cast<char>(rng());
      io.write(&c, 1);
    }
    io.close();
    // Either an InputError, or a model whose cross-references are all valid (no index that
    // points outside its image or to a missing point, camera or image).
    try {
      const Reconstruction rec = ReadColmapModel(dir.string());
      ++num_read;
      ExpectConsistent(rec);
    } catch (const InputError&) {
      ++num_rejected;
    }
  }
  EXPECT_EQ(num_read + num_rejected, 50);
  EXPECT_GT(num_rejected, 10);  // most byte flips in counts, ids and references are caught
  std::printf("corrupted binary models: %d rejected, %d read consistently\n", num_rejected, num_read);
}

TEST(ColmapIo, MissingModelIsInputError) {
  EXPECT_THROW(ReadColmapModel("/nonexistent/psfm/model"), InputError);
  const fs::path dir = FreshDir("empty");
  EXPECT_THROW(ReadColmapModel(dir.string()), InputError);
}

}  // namespace
}  // namespace psfm
