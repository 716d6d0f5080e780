// libFuzzer target: job specs (`psfm reconstruct --job spec.json`): JSON parse, JobFromJson and
// the mapper options' Check(), the steps a job runs before its first stage.
#include <nlohmann/json.hpp>

#include "core/check.h"
#include "parallel/jobs.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nlohmann::json spec;
  try {
    spec = nlohmann::json::parse(data, data + size);
  } catch (const nlohmann::json::exception&) {
    return 0;  // the command turns this into an InputError naming the file
  }
  try {
    const psfm::ReconstructionJob job = psfm::JobFromJson(spec);
    job.mapper.Check();
    // What was accepted serialises back to the same job.
    const psfm::ReconstructionJob again = psfm::JobFromJson(psfm::JobToJson(job));
    if (again.name != job.name || again.image_ids != job.image_ids || again.output_dir != job.output_dir)
      __builtin_trap();
  } catch (const psfm::InputError&) {
  }
  return 0;
}
