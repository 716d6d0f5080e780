#include "features/shard_io.h"

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>

#include "core/check.h"

namespace psfm {
namespace {

namespace fs = std::filesystem;

constexpr char kExtractMagic[] = "psfm extract shard 1\n";
constexpr char kMatchMagic[] = "psfm match shard 1\n";
constexpr char kEnd[] = "end\n";

// Buffered binary output to a temporary file, renamed to `path` by Commit.
class ShardWriter {
 public:
  explicit ShardWriter(const std::string& path)
      : path_(path), tmp_(path + ".tmp." + std::to_string(getpid())) {
    file_ = std::fopen(tmp_.c_str(), "wb");
    if (file_ == nullptr) throw InputError(path + ": cannot write the shard (" + std::strerror(errno) + ")");
  }
  ~ShardWriter() {
    if (file_ != nullptr) {
      std::fclose(file_);
      std::remove(tmp_.c_str());
    }
  }
  void Bytes(const void* data, size_t size) {
    if (size > 0 && std::fwrite(data, 1, size, file_) != size) ok_ = false;
  }
  template <typename T>
  void Pod(const T& value) {
    Bytes(&value, sizeof(T));
  }
  void String(const std::string& s) {
    Pod<uint64_t>(s.size());
    Bytes(s.data(), s.size());
  }
  void OptionalDouble(const std::optional<double>& v) {
    Pod<uint8_t>(v.has_value());
    Pod<double>(v.value_or(0));
  }
  void Commit() {
    ok_ = ok_ && std::fflush(file_) == 0 && fsync(fileno(file_)) == 0;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    std::error_code ec;
    if (ok_ && closed) fs::rename(tmp_, path_, ec);
    if (!ok_ || !closed || ec) {
      std::remove(tmp_.c_str());
      throw InputError(path_ + ": cannot write the shard (disk full?)");
    }
  }

 private:
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
  bool ok_ = true;
};

class ShardReader {
 public:
  explicit ShardReader(const std::string& path) : path_(path) {
    file_ = std::fopen(path.c_str(), "rb");
    if (file_ == nullptr) throw InputError(path + ": cannot open the shard (" + std::strerror(errno) + ")");
  }
  ~ShardReader() { std::fclose(file_); }
  void Bytes(void* data, size_t size) {
    if (size > 0 && std::fread(data, 1, size, file_) != size)
      throw InputError(path_ + ": truncated shard file (written by an element that did not finish?)");
  }
  template <typename T>
  T Pod() {
    T value;
    Bytes(&value, sizeof(T));
    return value;
  }
  size_t Count(size_t max) {
    const uint64_t n = Pod<uint64_t>();
    if (n > max) throw InputError(path_ + ": corrupt shard file (count " + std::to_string(n) + ")");
    return static_cast<size_t>(n);
  }
  std::string String() {
    std::string s(Count(1 << 20), '\0');
    Bytes(s.data(), s.size());
    return s;
  }
  std::optional<double> OptionalDouble() {
    const bool has = Pod<uint8_t>() != 0;
    const double v = Pod<double>();
    return has ? std::optional<double>(v) : std::nullopt;
  }
  void Expect(const char* text) {
    std::string got(std::strlen(text), '\0');
    Bytes(got.data(), got.size());
    if (got != text) throw InputError(path_ + ": not a psfm shard file of this kind (or corrupt)");
  }
  void End() {
    Expect(kEnd);
    if (std::fgetc(file_) != EOF) throw InputError(path_ + ": corrupt shard file (data after the end mark)");
  }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
};

constexpr size_t kMaxRecords = size_t{1} << 32;

void WriteHeader(ShardWriter* w, const char* magic, const ShardInfo& info, size_t count) {
  w->Bytes(magic, std::strlen(magic));
  w->Pod<double>(info.seconds);
  w->Pod<uint64_t>(info.peak_memory_bytes);
  w->Pod<uint64_t>(count);
}

size_t ReadHeader(ShardReader* r, const char* magic, ShardInfo* info) {
  r->Expect(magic);
  ShardInfo i;
  i.seconds = r->Pod<double>();
  i.peak_memory_bytes = r->Pod<uint64_t>();
  if (info != nullptr) *info = i;
  return r->Count(kMaxRecords);
}

void WriteMatchList(ShardWriter* w, const std::vector<FeatureMatch>& matches) {
  w->Pod<uint64_t>(matches.size());
  for (const FeatureMatch& m : matches) {
    w->Pod<uint32_t>(m.idx1);
    w->Pod<uint32_t>(m.idx2);
  }
}

std::vector<FeatureMatch> ReadMatchList(ShardReader* r) {
  std::vector<FeatureMatch> matches(r->Count(kMaxRecords));
  for (FeatureMatch& m : matches) {
    m.idx1 = r->Pod<uint32_t>();
    m.idx2 = r->Pod<uint32_t>();
  }
  return matches;
}

}  // namespace

void WriteExtractionShard(const std::string& path, const std::vector<DescribedImage>& images, const ShardInfo& info) {
  ShardWriter w(path);
  WriteHeader(&w, kExtractMagic, info, images.size());
  for (const DescribedImage& image : images) {
    w.String(image.name);
    w.Pod<uint8_t>(image.ok);
    w.String(image.error);
    w.Pod<int32_t>(image.width);
    w.Pod<int32_t>(image.height);
    const ImageExif& e = image.exif;
    w.String(e.make);
    w.String(e.model);
    w.String(e.lens_model);
    w.OptionalDouble(e.focal_length_mm);
    w.OptionalDouble(e.focal_length_35mm);
    w.OptionalDouble(e.focal_plane_px_per_mm);
    w.Pod<int32_t>(e.focal_plane_reference_width_px);
    w.Pod<uint8_t>(e.gps.has_value());
    const Eigen::Vector3d gps = e.gps.value_or(Eigen::Vector3d::Zero());
    for (int k = 0; k < 3; ++k) w.Pod<double>(gps[k]);
    const SiftFeatures& f = image.features;
    PSFM_CHECK(static_cast<size_t>(f.descriptors.rows()) == f.keypoints.size() || !image.ok);
    w.Pod<uint64_t>(f.keypoints.size());
    for (const Keypoint& k : f.keypoints)
      for (float v : {k.x, k.y, k.scale, k.orientation}) w.Pod<float>(v);
    w.Pod<uint64_t>(static_cast<uint64_t>(f.descriptors.rows()));
    w.Bytes(f.descriptors.data(), static_cast<size_t>(f.descriptors.size()));
  }
  w.Bytes(kEnd, std::strlen(kEnd));
  w.Commit();
}

std::vector<DescribedImage> ReadExtractionShard(const std::string& path, ShardInfo* info) {
  ShardReader r(path);
  std::vector<DescribedImage> images(ReadHeader(&r, kExtractMagic, info));
  for (DescribedImage& image : images) {
    image.name = r.String();
    image.ok = r.Pod<uint8_t>() != 0;
    image.error = r.String();
    image.width = r.Pod<int32_t>();
    image.height = r.Pod<int32_t>();
    ImageExif& e = image.exif;
    e.make = r.String();
    e.model = r.String();
    e.lens_model = r.String();
    e.focal_length_mm = r.OptionalDouble();
    e.focal_length_35mm = r.OptionalDouble();
    e.focal_plane_px_per_mm = r.OptionalDouble();
    e.focal_plane_reference_width_px = r.Pod<int32_t>();
    const bool has_gps = r.Pod<uint8_t>() != 0;
    Eigen::Vector3d gps;
    for (int k = 0; k < 3; ++k) gps[k] = r.Pod<double>();
    if (has_gps) e.gps = gps;
    SiftFeatures& f = image.features;
    f.keypoints.resize(r.Count(kMaxRecords));
    for (Keypoint& k : f.keypoints) {
      k.x = r.Pod<float>();
      k.y = r.Pod<float>();
      k.scale = r.Pod<float>();
      k.orientation = r.Pod<float>();
    }
    f.descriptors.resize(static_cast<Eigen::Index>(r.Count(kMaxRecords)), 128);
    r.Bytes(f.descriptors.data(), static_cast<size_t>(f.descriptors.size()));
  }
  r.End();
  return images;
}

void WriteMatchShard(const std::string& path, const std::vector<VerifiedPair>& pairs, const ShardInfo& info) {
  ShardWriter w(path);
  WriteHeader(&w, kMatchMagic, info, pairs.size());
  for (const VerifiedPair& p : pairs) {
    w.Pod<uint32_t>(p.id1);
    w.Pod<uint32_t>(p.id2);
    w.Pod<uint8_t>(p.matched);
    WriteMatchList(&w, p.matches);
    w.Pod<int32_t>(static_cast<int32_t>(p.geometry.config));
    WriteMatchList(&w, p.geometry.inliers);
    for (const Eigen::Matrix3d* m : {&p.geometry.F, &p.geometry.E, &p.geometry.H})
      for (int k = 0; k < 9; ++k) w.Pod<double>((*m)(k / 3, k % 3));
  }
  w.Bytes(kEnd, std::strlen(kEnd));
  w.Commit();
}

std::vector<VerifiedPair> ReadMatchShard(const std::string& path, ShardInfo* info) {
  ShardReader r(path);
  std::vector<VerifiedPair> pairs(ReadHeader(&r, kMatchMagic, info));
  for (VerifiedPair& p : pairs) {
    p.id1 = r.Pod<uint32_t>();
    p.id2 = r.Pod<uint32_t>();
    p.matched = r.Pod<uint8_t>() != 0;
    p.matches = ReadMatchList(&r);
    p.geometry.config = static_cast<TwoViewConfig>(r.Pod<int32_t>());
    p.geometry.inliers = ReadMatchList(&r);
    for (Eigen::Matrix3d* m : {&p.geometry.F, &p.geometry.E, &p.geometry.H})
      for (int k = 0; k < 9; ++k) (*m)(k / 3, k % 3) = r.Pod<double>();
  }
  r.End();
  return pairs;
}

}  // namespace psfm
