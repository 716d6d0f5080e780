#include "scene/colmap_io.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/check.h"

namespace psfm {
namespace fs = std::filesystem;
namespace {

// Number of parameters of every COLMAP camera model, by model id (COLMAP 3.8 camera_models.h).
int ColmapNumParamsById(int model_id) {
  static const int kNum[] = {3, 4, 4, 5, 8, 8, 12, 5, 4, 5, 12};
  return (model_id >= 0 && model_id < 11) ? kNum[model_id] : -1;
}

// Track of a point restricted to registered images (what is written).
std::vector<TrackElement> WrittenTrack(const Reconstruction& rec, const Point3D& p) {
  std::vector<TrackElement> t;
  t.reserve(p.track.size());
  for (const auto& el : p.track) {
    const auto it = rec.images.find(el.image_id);
    if (it != rec.images.end() && it->second.registered) t.push_back(el);
  }
  return t;
}

// ---------------------------------------------------------------- text

std::string Fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

void WriteCamerasText(const Reconstruction& rec, std::ostream& out) {
  out << "# Camera list with one line of data per camera:\n"
         "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      << "# Number of cameras: " << rec.cameras.size() << "\n";
  for (const auto& [id, cam] : rec.cameras) {
    std::string model;
    std::vector<double> params;
    CameraToColmap(cam, &model, &params);
    out << id << " " << model << " " << cam.width << " " << cam.height;
    for (double p : params) out << " " << Fmt(p);
    out << "\n";
  }
}

void WriteImagesText(const Reconstruction& rec, std::ostream& out) {
  size_t n = 0, obs = 0;
  for (const auto& kv : rec.images)
    if (kv.second.registered) {
      ++n;
      obs += kv.second.NumPoints3D();
    }
  out << "# Image list with two lines of data per image:\n"
         "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
         "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
      << "# Number of images: " << n << ", mean observations per image: " << (n == 0 ? 0.0 : double(obs) / n) << "\n";
  for (const auto& [id, im] : rec.images) {
    if (!im.registered) continue;
    if (im.name.empty() || im.name.find_first_of(" \t\r\n") != std::string::npos)
      throw InputError("images.txt cannot store image name '" + im.name + "' (empty or with whitespace)");
    const auto& q = im.cam_from_world.rotation;
    const auto& t = im.cam_from_world.translation;
    out << id << " " << Fmt(q.w()) << " " << Fmt(q.x()) << " " << Fmt(q.y()) << " " << Fmt(q.z()) << " " << Fmt(t.x())
        << " " << Fmt(t.y()) << " " << Fmt(t.z()) << " " << im.camera_id << " " << im.name << "\n";
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      const Point2D& p = im.points2D[k];
      if (k > 0) out << " ";
      out << Fmt(p.xy.x()) << " " << Fmt(p.xy.y()) << " ";
      if (p.HasPoint3D()) out << p.point3D_id; else out << -1;
    }
    out << "\n";
  }
}

void WritePointsText(const Reconstruction& rec, std::ostream& out) {
  const std::vector<point3D_t> ids = SortedPointIds(rec);
  out << "# 3D point list with one line of data per point:\n"
         "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
      << "# Number of points: " << ids.size() << ", mean track length: " << MeanTrackLength(rec) << "\n";
  for (point3D_t id : ids) {
    const Point3D& p = rec.points3D.at(id);
    out << id << " " << Fmt(p.xyz.x()) << " " << Fmt(p.xyz.y()) << " " << Fmt(p.xyz.z()) << " " << int(p.color[0])
        << " " << int(p.color[1]) << " " << int(p.color[2]) << " " << Fmt(p.error);
    for (const auto& el : WrittenTrack(rec, p)) out << " " << el.image_id << " " << el.point2D_idx;
    out << "\n";
  }
}

// Whitespace tokens of one line, parsed with full-consumption checks; errors name file:line.
class LineParser {
 public:
  LineParser(const std::string& path, size_t line_no, const std::string& line) : path_(path), line_no_(line_no) {
    std::istringstream s(line);
    std::string tok;
    while (s >> tok) tokens_.push_back(tok);
  }
  size_t size() const { return tokens_.size(); }
  [[noreturn]] void Fail(const std::string& msg) const {
    throw InputError(path_ + ":" + std::to_string(line_no_) + ": " + msg);
  }
  const std::string& Str(size_t i, const char* what) const {
    if (i >= tokens_.size()) Fail(std::string("missing ") + what);
    return tokens_[i];
  }
  double Double(size_t i, const char* what) const {
    const std::string& t = Str(i, what);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0' || errno == ERANGE) Fail(std::string("bad ") + what + " '" + t + "'");
    return v;
  }
  int64_t Int(size_t i, const char* what, int64_t lo, int64_t hi) const {
    const std::string& t = Str(i, what);
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(t.c_str(), &end, 10);
    if (end == t.c_str() || *end != '\0' || errno == ERANGE || v < lo || v > hi)
      Fail(std::string("bad ") + what + " '" + t + "'");
    return v;
  }
  uint64_t UInt64(size_t i, const char* what) const {
    const std::string& t = Str(i, what);
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
    if (t[0] == '-' || end == t.c_str() || *end != '\0' || errno == ERANGE) Fail(std::string("bad ") + what + " '" + t + "'");
    return v;
  }

 private:
  std::string path_;
  size_t line_no_;
  std::vector<std::string> tokens_;
};

// All lines of a stream, without a trailing '\r'.
std::vector<std::string> ReadLines(std::istream& in) {
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool IsSkippable(const std::string& line) {
  const size_t p = line.find_first_not_of(" \t");
  return p == std::string::npos || line[p] == '#';
}

constexpr int64_t kMaxU32 = 0xFFFFFFFFLL;

void ReadCamerasText(std::istream& in, const std::string& path, Reconstruction* rec) {
  const std::vector<std::string> lines = ReadLines(in);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (IsSkippable(lines[i])) continue;
    const LineParser p(path, i + 1, lines[i]);
    const camera_t id = static_cast<camera_t>(p.Int(0, "CAMERA_ID", 0, kMaxU32 - 1));
    const std::string& model = p.Str(1, "MODEL");
    const int width = static_cast<int>(p.Int(2, "WIDTH", 0, 1 << 30));
    const int height = static_cast<int>(p.Int(3, "HEIGHT", 0, 1 << 30));
    std::vector<double> params;
    for (size_t k = 4; k < p.size(); ++k) params.push_back(p.Double(k, "PARAMS"));
    if (rec->cameras.count(id)) p.Fail("duplicate CAMERA_ID " + std::to_string(id));
    try {
      rec->cameras[id] = CameraFromColmap(id, model, width, height, params);
    } catch (const InputError& e) {
      p.Fail(e.what());
    }
  }
}

void ReadImagesText(std::istream& in, const std::string& path, Reconstruction* rec) {
  const std::vector<std::string> lines = ReadLines(in);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (IsSkippable(lines[i])) continue;
    const LineParser p(path, i + 1, lines[i]);
    if (p.size() != 10) p.Fail("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 fields), got " + std::to_string(p.size()));
    Image im;
    im.image_id = static_cast<image_t>(p.Int(0, "IMAGE_ID", 0, kMaxU32 - 1));
    im.cam_from_world.rotation = Eigen::Quaterniond(p.Double(1, "QW"), p.Double(2, "QX"), p.Double(3, "QY"), p.Double(4, "QZ"));
    im.cam_from_world.translation = Eigen::Vector3d(p.Double(5, "TX"), p.Double(6, "TY"), p.Double(7, "TZ"));
    im.camera_id = static_cast<camera_t>(p.Int(8, "CAMERA_ID", 0, kMaxU32 - 1));
    im.name = p.Str(9, "NAME");
    im.registered = true;
    if (!rec->cameras.count(im.camera_id)) p.Fail("unknown CAMERA_ID " + std::to_string(im.camera_id));
    if (rec->images.count(im.image_id)) p.Fail("duplicate IMAGE_ID " + std::to_string(im.image_id));
    if (i + 1 >= lines.size()) p.Fail("missing POINTS2D line");
    ++i;
    const LineParser q(path, i + 1, lines[i]);
    if (q.size() % 3 != 0) q.Fail("POINTS2D must be X Y POINT3D_ID triples, got " + std::to_string(q.size()) + " values");
    im.points2D.resize(q.size() / 3);
    for (size_t k = 0; k < im.points2D.size(); ++k) {
      im.points2D[k].xy = Eigen::Vector2d(q.Double(3 * k, "X"), q.Double(3 * k + 1, "Y"));
      const std::string& id = q.Str(3 * k + 2, "POINT3D_ID");
      im.points2D[k].point3D_id = id == "-1" ? kInvalidPoint3DId : q.UInt64(3 * k + 2, "POINT3D_ID");
    }
    rec->images[im.image_id] = std::move(im);
  }
}

// Reads points3D.txt; returns the line number of each point for the consistency check.
std::unordered_map<point3D_t, size_t> ReadPointsText(std::istream& in, const std::string& path, Reconstruction* rec) {
  std::unordered_map<point3D_t, size_t> where;
  const std::vector<std::string> lines = ReadLines(in);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (IsSkippable(lines[i])) continue;
    const LineParser p(path, i + 1, lines[i]);
    if (p.size() < 8 || (p.size() - 8) % 2 != 0)
      p.Fail("expected POINT3D_ID X Y Z R G B ERROR followed by (IMAGE_ID POINT2D_IDX) pairs");
    const point3D_t id = p.UInt64(0, "POINT3D_ID");
    if (id == kInvalidPoint3DId) p.Fail("invalid POINT3D_ID");
    Point3D pt;
    pt.xyz = Eigen::Vector3d(p.Double(1, "X"), p.Double(2, "Y"), p.Double(3, "Z"));
    for (int c = 0; c < 3; ++c) pt.color[c] = static_cast<uint8_t>(p.Int(4 + c, "R/G/B", 0, 255));
    pt.error = p.Double(7, "ERROR");
    for (size_t k = 8; k < p.size(); k += 2)
      pt.track.push_back({static_cast<image_t>(p.Int(k, "IMAGE_ID", 0, kMaxU32 - 1)),
                          static_cast<point2D_t>(p.Int(k + 1, "POINT2D_IDX", 0, kMaxU32 - 1))});
    if (!rec->points3D.emplace(id, std::move(pt)).second) p.Fail("duplicate POINT3D_ID " + std::to_string(id));
    where[id] = i + 1;
  }
  return where;
}

}  // namespace

namespace {

// Cross-checks tracks against the images' Point2D links; `point_where(id)` / `image_where(id)`
// name the file and line (or record) of a point / image for the error message.
template <typename PointWhere, typename ImageWhere>
void ValidateLinks(const Reconstruction& rec, const PointWhere& point_where, const ImageWhere& image_where) {
  size_t track_total = 0;
  for (const auto& [id, pt] : rec.points3D) {
    for (const auto& el : pt.track) {
      const auto it = rec.images.find(el.image_id);
      if (it == rec.images.end())
        throw InputError(point_where(id) + ": track references unknown IMAGE_ID " + std::to_string(el.image_id));
      if (el.point2D_idx >= it->second.points2D.size())
        throw InputError(point_where(id) + ": POINT2D_IDX " + std::to_string(el.point2D_idx) + " out of range for image " +
                         std::to_string(el.image_id));
      if (it->second.points2D[el.point2D_idx].point3D_id != id)
        throw InputError(point_where(id) + ": image " + std::to_string(el.image_id) + " point " +
                         std::to_string(el.point2D_idx) + " does not link back to point " + std::to_string(id));
    }
    track_total += pt.track.size();
  }
  size_t linked = 0;
  for (const auto& [id, im] : rec.images) {
    for (const auto& p : im.points2D) {
      if (!p.HasPoint3D()) continue;
      if (!rec.points3D.count(p.point3D_id))
        throw InputError(image_where(id) + ": POINT3D_ID " + std::to_string(p.point3D_id) + " is not in points3D");
      ++linked;
    }
  }
  if (linked != track_total)
    throw InputError(image_where(rec.images.empty() ? 0 : rec.images.begin()->first) +
                     ": images observe points whose tracks do not list them (" + std::to_string(linked) + " links, " +
                     std::to_string(track_total) + " track elements)");
}

void FinishRead(Reconstruction* rec) {
  point3D_t max_id = 0;
  for (const auto& kv : rec->points3D) max_id = std::max(max_id, kv.first);
  rec->next_point3D_id = max_id + 1;
}

// ---------------------------------------------------------------- binary

std::string ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open '" + path + "'");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Little-endian reader over a whole file held in memory, with bounds checks; `path` names the
// file in messages.
class BinaryReader {
 public:
  BinaryReader(const std::string& data, const std::string& path) : path_(path), data_(data) {}
  void SetRecord(const std::string& what, uint64_t index) {
    what_ = what;
    index_ = index;
  }
  [[noreturn]] void Fail(const std::string& msg) const {
    throw InputError(path_ + ": " + what_ + " " + std::to_string(index_) + " (byte " + std::to_string(pos_) + "): " + msg);
  }
  template <typename T>
  T Read() {
    if (data_.size() - pos_ < sizeof(T)) Fail("unexpected end of file");
    T v;
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string ReadString() {
    const size_t end = data_.find('\0', pos_);
    if (end == std::string::npos) Fail("unterminated name");
    std::string s = data_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return s;
  }
  // A count of items of at least min_item_bytes each; rejects counts the file cannot hold.
  uint64_t ReadCount(size_t min_item_bytes) {
    const uint64_t n = Read<uint64_t>();
    if (n > (data_.size() - pos_) / std::max<size_t>(1, min_item_bytes)) Fail("count " + std::to_string(n) + " exceeds file size");
    return n;
  }
  bool AtEnd() const { return pos_ == data_.size(); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  const std::string& data_;  // owned by the caller
  std::string what_ = "header";
  size_t pos_ = 0;
  uint64_t index_ = 0;
};

template <typename T>
void Put(std::string* buf, T v) {
  buf->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

std::string CamerasBinary(const Reconstruction& rec) {
  std::string b;
  Put<uint64_t>(&b, rec.cameras.size());
  for (const auto& [id, cam] : rec.cameras) {
    std::string model;
    std::vector<double> params;
    CameraToColmap(cam, &model, &params);
    Put<uint32_t>(&b, id);
    Put<int32_t>(&b, ColmapModelId(model));
    Put<uint64_t>(&b, static_cast<uint64_t>(cam.width));
    Put<uint64_t>(&b, static_cast<uint64_t>(cam.height));
    for (double p : params) Put<double>(&b, p);
  }
  return b;
}

std::string ImagesBinary(const Reconstruction& rec) {
  std::string b;
  Put<uint64_t>(&b, NumRegisteredImages(rec));
  for (const auto& [id, im] : rec.images) {
    if (!im.registered) continue;
    if (im.name.find('\0') != std::string::npos) throw InputError("image name with NUL byte cannot be written");
    const auto& q = im.cam_from_world.rotation;
    const auto& t = im.cam_from_world.translation;
    Put<uint32_t>(&b, id);
    for (double v : {q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z()}) Put<double>(&b, v);
    Put<uint32_t>(&b, im.camera_id);
    b.append(im.name);
    b.push_back('\0');
    Put<uint64_t>(&b, im.points2D.size());
    for (const auto& p : im.points2D) {
      Put<double>(&b, p.xy.x());
      Put<double>(&b, p.xy.y());
      Put<uint64_t>(&b, p.point3D_id);
    }
  }
  return b;
}

std::string PointsBinary(const Reconstruction& rec) {
  std::string b;
  const std::vector<point3D_t> ids = SortedPointIds(rec);
  Put<uint64_t>(&b, ids.size());
  for (point3D_t id : ids) {
    const Point3D& p = rec.points3D.at(id);
    Put<uint64_t>(&b, id);
    for (int k = 0; k < 3; ++k) Put<double>(&b, p.xyz[k]);
    for (int k = 0; k < 3; ++k) Put<uint8_t>(&b, p.color[k]);
    Put<double>(&b, p.error);
    const std::vector<TrackElement> track = WrittenTrack(rec, p);
    Put<uint64_t>(&b, track.size());
    for (const auto& el : track) {
      Put<uint32_t>(&b, el.image_id);
      Put<uint32_t>(&b, el.point2D_idx);
    }
  }
  return b;
}

void ReadCamerasBinary(BinaryReader* r, Reconstruction* rec) {
  const uint64_t n = r->ReadCount(24);
  for (uint64_t i = 0; i < n; ++i) {
    r->SetRecord("camera", i);
    const camera_t id = r->Read<uint32_t>();
    const int32_t model_id = r->Read<int32_t>();
    const uint64_t width = r->Read<uint64_t>(), height = r->Read<uint64_t>();
    const int num_params = ColmapNumParamsById(model_id);
    if (num_params < 0) r->Fail("unknown camera model id " + std::to_string(model_id));
    if (width > (1u << 30) || height > (1u << 30)) r->Fail("implausible image size");
    std::vector<double> params(num_params);
    for (double& p : params) p = r->Read<double>();
    if (rec->cameras.count(id)) r->Fail("duplicate camera id " + std::to_string(id));
    try {
      rec->cameras[id] = CameraFromColmap(id, ColmapModelName(model_id), static_cast<int>(width),
                                          static_cast<int>(height), params);
    } catch (const InputError& e) {
      r->Fail(e.what());
    }
  }
  if (!r->AtEnd()) r->Fail("trailing bytes");
}

std::unordered_map<image_t, uint64_t> ReadImagesBinary(BinaryReader* r, Reconstruction* rec) {
  std::unordered_map<image_t, uint64_t> where;
  const uint64_t n = r->ReadCount(73);
  for (uint64_t i = 0; i < n; ++i) {
    r->SetRecord("image", i);
    Image im;
    im.image_id = r->Read<uint32_t>();
    double v[7];
    for (double& x : v) x = r->Read<double>();
    im.cam_from_world.rotation = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
    im.cam_from_world.translation = Eigen::Vector3d(v[4], v[5], v[6]);
    im.camera_id = r->Read<uint32_t>();
    im.name = r->ReadString();
    im.registered = true;
    const uint64_t np = r->ReadCount(24);
    im.points2D.resize(np);
    for (auto& p : im.points2D) {
      p.xy.x() = r->Read<double>();
      p.xy.y() = r->Read<double>();
      p.point3D_id = r->Read<uint64_t>();
    }
    if (!rec->cameras.count(im.camera_id)) r->Fail("unknown camera id " + std::to_string(im.camera_id));
    if (rec->images.count(im.image_id)) r->Fail("duplicate image id " + std::to_string(im.image_id));
    where[im.image_id] = i;
    rec->images[im.image_id] = std::move(im);
  }
  if (!r->AtEnd()) r->Fail("trailing bytes");
  return where;
}

std::unordered_map<point3D_t, uint64_t> ReadPointsBinary(BinaryReader* r, Reconstruction* rec) {
  std::unordered_map<point3D_t, uint64_t> where;
  const uint64_t n = r->ReadCount(43);
  for (uint64_t i = 0; i < n; ++i) {
    r->SetRecord("point", i);
    const point3D_t id = r->Read<uint64_t>();
    Point3D p;
    for (int k = 0; k < 3; ++k) p.xyz[k] = r->Read<double>();
    for (int k = 0; k < 3; ++k) p.color[k] = r->Read<uint8_t>();
    p.error = r->Read<double>();
    const uint64_t len = r->ReadCount(8);
    p.track.resize(len);
    for (auto& el : p.track) {
      el.image_id = r->Read<uint32_t>();
      el.point2D_idx = r->Read<uint32_t>();
    }
    if (id == kInvalidPoint3DId) r->Fail("invalid point id");
    if (!rec->points3D.emplace(id, std::move(p)).second) r->Fail("duplicate point id " + std::to_string(id));
    where[id] = i;
  }
  if (!r->AtEnd()) r->Fail("trailing bytes");
  return where;
}

// ---------------------------------------------------------------- atomic writing

void WriteFileOrThrow(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError("cannot write '" + path.string() + "'");
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.close();
  if (!out) throw InputError("error while writing '" + path.string() + "'");
}

template <typename Fn>
std::string ToText(const Fn& fn, const Reconstruction& rec) {
  std::ostringstream s;
  s.precision(6);
  fn(rec, s);
  return s.str();
}

}  // namespace

Reconstruction ReadColmapModelText(const std::string& dir) {
  std::ifstream files[3];
  const char* names[3] = {"cameras.txt", "images.txt", "points3D.txt"};
  for (int k = 0; k < 3; ++k) {
    const std::string path = (fs::path(dir) / names[k]).string();
    files[k].open(path);
    if (!files[k]) throw InputError("cannot open '" + path + "'");
  }
  return ParseColmapModelText(files[0], files[1], files[2], dir);
}

Reconstruction ParseColmapModelText(std::istream& cameras, std::istream& images, std::istream& points,
                                    const std::string& dir) {
  Reconstruction rec;
  const std::string cams = (fs::path(dir) / "cameras.txt").string();
  const std::string ims = (fs::path(dir) / "images.txt").string();
  const std::string pts = (fs::path(dir) / "points3D.txt").string();
  ReadCamerasText(cameras, cams, &rec);
  ReadImagesText(images, ims, &rec);
  const auto point_line = ReadPointsText(points, pts, &rec);
  ValidateLinks(
      rec, [&](point3D_t id) { return pts + ":" + std::to_string(point_line.at(id)); },
      [&](image_t id) { return ims + " (image " + std::to_string(id) + ")"; });
  FinishRead(&rec);
  return rec;
}

Reconstruction ReadColmapModelBinary(const std::string& dir) {
  std::string bytes[3];
  const char* names[3] = {"cameras.bin", "images.bin", "points3D.bin"};
  for (int k = 0; k < 3; ++k) bytes[k] = ReadFileBytes((fs::path(dir) / names[k]).string());
  return ParseColmapModelBinary(bytes[0], bytes[1], bytes[2], dir);
}

Reconstruction ParseColmapModelBinary(const std::string& cameras, const std::string& images,
                                      const std::string& points, const std::string& dir) {
  Reconstruction rec;
  BinaryReader cams(cameras, (fs::path(dir) / "cameras.bin").string());
  ReadCamerasBinary(&cams, &rec);
  BinaryReader ims(images, (fs::path(dir) / "images.bin").string());
  const auto image_rec = ReadImagesBinary(&ims, &rec);
  BinaryReader pts(points, (fs::path(dir) / "points3D.bin").string());
  const auto point_rec = ReadPointsBinary(&pts, &rec);
  ValidateLinks(
      rec, [&](point3D_t id) { return pts.path() + ": point " + std::to_string(point_rec.at(id)); },
      [&](image_t id) {
        const auto it = image_rec.find(id);
        return ims.path() + ": image " + std::to_string(it == image_rec.end() ? 0 : it->second);
      });
  FinishRead(&rec);
  return rec;
}

Reconstruction ReadColmapModel(const std::string& dir) {
  if (!fs::is_directory(dir)) throw InputError("model directory '" + dir + "' does not exist");
  if (fs::exists(fs::path(dir) / "cameras.bin")) return ReadColmapModelBinary(dir);
  if (fs::exists(fs::path(dir) / "cameras.txt")) return ReadColmapModelText(dir);
  throw InputError("'" + dir + "' holds no COLMAP model (no cameras.bin or cameras.txt)");
}

void WriteColmapModel(const Reconstruction& rec, const std::string& dir, ColmapFormat format) {
  std::vector<std::pair<std::string, std::string>> files;  // (name, content), built before touching disk
  if (format != ColmapFormat::kBinary) {
    files.emplace_back("cameras.txt", ToText(WriteCamerasText, rec));
    files.emplace_back("images.txt", ToText(WriteImagesText, rec));
    files.emplace_back("points3D.txt", ToText(WritePointsText, rec));
  }
  if (format != ColmapFormat::kText) {
    files.emplace_back("cameras.bin", CamerasBinary(rec));
    files.emplace_back("images.bin", ImagesBinary(rec));
    files.emplace_back("points3D.bin", PointsBinary(rec));
  }
  static std::atomic<int> counter{0};
  const fs::path target(dir);
  std::error_code ec;
  fs::create_directories(target, ec);
  if (!fs::is_directory(target)) throw InputError("cannot create model directory '" + dir + "'");
  const fs::path tmp = target / (".psfm_tmp_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::create_directories(tmp, ec);
  if (ec) throw InputError("cannot create '" + tmp.string() + "': " + ec.message());
  try {
    for (const auto& [name, content] : files) WriteFileOrThrow(tmp / name, content);
    for (const auto& [name, content] : files) {
      fs::rename(tmp / name, target / name, ec);
      if (ec) throw InputError("cannot move '" + (tmp / name).string() + "' into '" + dir + "': " + ec.message());
    }
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  fs::remove_all(tmp, ec);
}

}  // namespace psfm
