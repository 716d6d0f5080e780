#include "features/extraction.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include "core/check.h"
#include "core/thread_pool.h"
#include "core/timer.h"
#include "features/exif.h"
#include "features/image_reader.h"
#include "features/opencv_buffers.h"

namespace psfm {
namespace fs = std::filesystem;

void ExtractionOptions::Check() const {
  sift.Check();
  if (min_image_side_px < 1) throw InputError("ExtractionOptions.min_image_side_px must be >= 1 (pixels)");
  if (min_num_features < 0) throw InputError("ExtractionOptions.min_num_features must be >= 0");
}

std::vector<std::string> ListImageFiles(const std::string& image_dir) {
  std::error_code ec;
  if (!fs::is_directory(image_dir, ec)) throw InputError("image folder " + image_dir + ": not a directory");
  std::vector<std::string> names;
  std::string root_name = image_dir;  // without trailing separators, for lexically_relative
  while (root_name.size() > 1 && root_name.back() == '/') root_name.pop_back();
  const fs::path root(root_name);
  // Canonical paths of the folders from the root down to the one being listed: a folder (a
  // symbolic link) that resolves to one of them is a loop and is not entered.
  std::vector<fs::path> chain = {fs::canonical(root, ec)};
  const auto options = fs::directory_options::skip_permission_denied | fs::directory_options::follow_directory_symlink;
  auto it = fs::recursive_directory_iterator(root, options, ec);
  for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    chain.resize(static_cast<size_t>(it.depth()) + 1);
    const std::string leaf = it->path().filename().string();
    std::error_code entry_ec;  // a dangling link is no folder and no file, not an error
    const bool is_dir = it->is_directory(entry_ec);
    if (!leaf.empty() && leaf[0] == '.') {
      if (is_dir) it.disable_recursion_pending();
      continue;
    }
    if (is_dir) {
      const fs::path canonical = fs::canonical(it->path(), entry_ec);
      if (entry_ec || std::find(chain.begin(), chain.end(), canonical) != chain.end())
        it.disable_recursion_pending();  // a symbolic-link loop (or a dangling link)
      else
        chain.push_back(canonical);
      continue;
    }
    if (!it->is_regular_file(entry_ec)) continue;  // follows links to files
    names.push_back(it->path().lexically_relative(root).generic_string());
  }
  if (ec) throw InputError("image folder " + image_dir + ": cannot list it (" + ec.message() + ")");
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

using ImageResult = DescribedImage;

// Cameras: one per (make, model, lens, EXIF focal length, image size) group of this run, so
// images of different sizes or lenses never share a camera; cameras already in the database
// (an earlier run) are reused when their values match, once per group.
class CameraRegistry {
 public:
  CameraRegistry(Database* database, std::vector<Camera> file_cameras)
      : database_(database), file_cameras_(std::move(file_cameras)) {
    for (const Camera& c : database_->ReadAllCameras())
      known_.push_back({c, database_->ReadCameraPriorFocalLength(c.camera_id)});
  }

  // Camera id for an image, creating the camera if needed; nullopt + *error when the camera
  // file has no camera of this size. A new camera with the default focal adds a warning.
  std::optional<camera_t> Resolve(const ImageResult& r, std::string* error, ExtractionSummary* summary) {
    Camera camera;
    bool prior = true;
    std::string key;
    FocalPrior focal;
    if (!file_cameras_.empty()) {
      const Camera* match = nullptr;
      for (const Camera& c : file_cameras_)
        if (c.width == r.width && c.height == r.height) {
          match = &c;
          break;
        }
      if (match == nullptr) {
        *error = "image size " + std::to_string(r.width) + "x" + std::to_string(r.height) +
                 " matches no camera of the camera file";
        return std::nullopt;
      }
      camera = *match;
      key = "file " + std::to_string(match->camera_id);
    } else {
      focal = FocalPriorFromExif(r.exif, r.width, r.height);
      prior = focal.source != FocalSource::kDefault;
      camera = CenteredPinholeCamera(r.width, r.height, focal.focal_px);
      key = r.exif.make + "\n" + r.exif.model + "\n" + r.exif.lens_model + "\n" +
            std::to_string(r.exif.focal_length_mm.value_or(0)) + "\n" + std::to_string(r.width) + "x" +
            std::to_string(r.height) + "\n" + std::to_string(camera.fx());
    }
    if (auto it = by_key_.find(key); it != by_key_.end()) return it->second;
    for (const auto& [c, p] : known_)
      if (c.width == camera.width && c.height == camera.height && c.params == camera.params && p == prior &&
          !bound_.count(c.camera_id)) {
        bound_.insert(c.camera_id);
        return by_key_[key] = c.camera_id;
      }
    camera.camera_id = kInvalidCameraId;
    camera.camera_id = database_->WriteCamera(camera, prior);
    bound_.insert(camera.camera_id);
    ++summary->num_cameras_created;
    if (file_cameras_.empty() && !prior) {
      const std::string who = r.exif.make.empty() && r.exif.model.empty() ? "" : " (" + Trimmed(r.exif.make + " " + r.exif.model) + ")";
      summary->warnings.push_back("camera " + std::to_string(camera.camera_id) + ", " + std::to_string(r.width) + "x" +
                                  std::to_string(r.height) + who +
                                  ": no usable EXIF focal length, using the default 1.2 x max side = " +
                                  std::to_string(static_cast<int>(std::lround(camera.fx()))) +
                                  " px (give --camera, or let self-calibration refine it)");
    }
    return by_key_[key] = camera.camera_id;
  }

 private:
  static std::string Trimmed(const std::string& s) {
    const size_t b = s.find_first_not_of(' '), e = s.find_last_not_of(' ');
    return b == std::string::npos ? "" : s.substr(b, e - b + 1);
  }

  Database* database_;
  std::vector<Camera> file_cameras_;
  std::vector<std::pair<Camera, bool>> known_;
  std::map<std::string, camera_t> by_key_;  // group key -> camera of this run
  std::set<camera_t> bound_;                // cameras already given to a group
};

ImageResult ProcessImage(const std::string& path, const ExtractionOptions& options) {
  ImageResult r;
  std::optional<GrayImage> image = ReadGrayImage(path, &r.error);
  if (!image) return r;
  r.width = image->width;
  r.height = image->height;
  if (std::min(r.width, r.height) < options.min_image_side_px) {
    r.error = "image is " + std::to_string(r.width) + "x" + std::to_string(r.height) + " pixels, too small (at least " +
              std::to_string(options.min_image_side_px) + " pixels a side)";
    return r;
  }
  r.exif = ReadImageExif(path);
  r.features = ExtractSift(*image, options.sift);
  if (r.features.keypoints.size() < static_cast<size_t>(options.min_num_features)) {
    r.error = "only " + std::to_string(r.features.keypoints.size()) + " features found (at least " +
              std::to_string(options.min_num_features) + " needed): a blank or featureless image";
    return r;
  }
  r.ok = true;
  return r;
}

// OpenCV buffers kept for reuse during extraction (features/opencv_buffers.h): about one
// image's SIFT pyramids per worker (1.5 GB at the default 3200 px).
size_t BufferCacheBytes(int threads) { return static_cast<size_t>(std::max(1, threads)) * (size_t{3} << 29); }

}  // namespace

std::vector<DescribedImage> DescribeImages(const std::string& image_dir, const std::vector<std::string>& names,
                                           const ExtractionOptions& options, const ProgressCallback& progress) {
  options.Check();
  std::vector<DescribedImage> results(names.size());
  std::atomic<size_t> finished{0};
  if (!names.empty()) ReportProgress(progress, "extract", 0, names.size());
  const int threads = ResolveThreads(options.num_threads);
  const ScopedBufferCache cache(BufferCacheBytes(threads));
  ParallelFor(0, names.size(), threads, [&](size_t i) {
    results[i] = ProcessImage((fs::path(image_dir) / names[i]).string(), options);
    results[i].name = names[i];
    ReportProgress(progress, "extract", ++finished, names.size());
  });
  return results;
}

struct ExtractionWriter::Impl {
  Impl(Database* db, std::vector<Camera> file_cameras) : database(db), cameras(db, std::move(file_cameras)) {}
  Database* database;
  CameraRegistry cameras;
};

ExtractionWriter::ExtractionWriter(Database* database, const ExtractionOptions& options) {
  PSFM_CHECK(database != nullptr);
  std::vector<Camera> file_cameras;
  if (!options.camera_file.empty()) file_cameras = ReadCamerasText(options.camera_file);
  impl_ = std::make_unique<Impl>(database, std::move(file_cameras));
}

ExtractionWriter::~ExtractionWriter() = default;

void ExtractionWriter::Write(DescribedImage& r, ExtractionSummary* summary) {
  Database* database = impl_->database;
  std::optional<ImageRecord> rec = database->ReadImageByName(r.name);
  if (rec && database->ExistsKeypoints(rec->image_id) && database->ExistsDescriptors(rec->image_id)) {
    ++summary->num_already_done;
    return;
  }
  if (r.ok) {
    DatabaseTransaction transaction(database);
    if (!rec) {
      std::optional<camera_t> camera_id = impl_->cameras.Resolve(r, &r.error, summary);
      if (camera_id) {
        ImageRecord image;
        image.name = r.name;
        image.camera_id = *camera_id;
        if (r.exif.gps) image.gps_prior = *r.exif.gps;
        image.image_id = database->WriteImage(image);
        rec = image;
      }
    }
    if (rec) {
      database->WriteKeypoints(rec->image_id, r.features.keypoints);
      database->WriteDescriptors(rec->image_id, r.features.descriptors);
      transaction.Commit();
      ++summary->num_extracted;
      summary->num_features += r.features.keypoints.size();
      return;
    }
  }
  summary->failed.emplace_back(r.name, r.error);
}

ExtractionSummary ExtractFeatures(const std::string& image_dir, Database* database, const ExtractionOptions& options,
                                  const ProgressCallback& progress) {
  options.Check();
  PSFM_CHECK(database != nullptr);
  Timer timer;
  ExtractionSummary summary;
  const std::vector<std::string> names = ListImageFiles(image_dir);
  summary.num_files = names.size();
  if (names.empty()) throw InputError("image folder " + image_dir + ": no files");
  ExtractionWriter writer(database, options);

  // Resume: images whose features are already stored are not decoded again.
  std::vector<std::string> todo;
  for (const std::string& name : names) {
    const std::optional<ImageRecord> rec = database->ReadImageByName(name);
    if (rec && database->ExistsKeypoints(rec->image_id) && database->ExistsDescriptors(rec->image_id))
      ++summary.num_already_done;
    else
      todo.push_back(name);
  }
  const int threads = ResolveThreads(options.num_threads);
  const ScopedBufferCache cache(BufferCacheBytes(threads));
  // Workers take the images in name order; each result is written (one transaction per image,
  // in name order) as soon as every earlier one is, by whichever worker finds it next in line,
  // so no worker waits for a batch. At most `window` results wait in memory.
  const size_t window = 2 * static_cast<size_t>(threads);
  std::mutex mutex;
  std::condition_variable written;
  std::map<size_t, ImageResult> ready;  // finished, not yet written
  size_t next_write = 0;
  bool writing = false, failed = false;
  std::atomic<size_t> finished{0};
  if (!todo.empty()) ReportProgress(progress, "extract", 0, todo.size());
  ParallelFor(0, todo.size(), threads, [&](size_t i) {
    try {
      {
        std::unique_lock<std::mutex> lock(mutex);
        written.wait(lock, [&] { return failed || i < next_write + window; });
        if (failed) return;
      }
      ImageResult result = ProcessImage((fs::path(image_dir) / todo[i]).string(), options);
      result.name = todo[i];
      ReportProgress(progress, "extract", ++finished, todo.size());
      std::unique_lock<std::mutex> lock(mutex);
      ready.emplace(i, std::move(result));
      if (writing) return;  // the worker writing now takes it when its turn comes
      writing = true;
      while (!ready.empty() && ready.begin()->first == next_write) {
        ImageResult r = std::move(ready.begin()->second);
        ready.erase(ready.begin());
        lock.unlock();
        writer.Write(r, &summary);
        lock.lock();
        ++next_write;
        written.notify_all();
      }
      writing = false;
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      failed = true;
      written.notify_all();
      throw;
    }
  });
  PSFM_CHECK(ready.empty() && next_write == todo.size());
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

}  // namespace psfm
