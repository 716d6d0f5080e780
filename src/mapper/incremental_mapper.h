// The incremental SfM engine (paper section III-A): initial pair, next-best view, absolute
// pose registration, triangulation, local and global BA on a growing schedule. The driver
// calls one function per stage (see docs/mapper.md for where to change a stage).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/progress.h"
#include "mapper/mapper_options.h"
#include "scene/mapper_input.h"
#include "scene/scene.h"

namespace psfm {

struct MapperResult {
  std::vector<Reconstruction> models;        // largest first
  std::map<image_t, std::string> unregistered;  // image -> reason
  MapperStats stats;
};

MapperResult RunIncrementalMapper(const MapperInput& input, const IncrementalMapperOptions& options,
                                  const ProgressCallback& progress = {});

}  // namespace psfm
