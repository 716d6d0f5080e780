// Regression tests for inputs found by the libFuzzer targets (tests/fuzz/) in the parallel
// layer's parsers: job specs (job_json_fuzz).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/check.h"
#include "parallel/jobs.h"

namespace psfm {
namespace {

nlohmann::json Spec(const std::string& mapper_json, const std::string& ids = "[1, 2]") {
  return nlohmann::json::parse(R"({"name": "j", "database_path": "d.db", "output_dir": "o", "image_ids": )" + ids +
                               R"(, "mapper": )" + mapper_json + "}");
}

std::string ErrorOf(const nlohmann::json& spec) {
  try {
    JobFromJson(spec);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// get<int>() of a number outside int's range was undefined behaviour (UBSan float-cast-overflow);
// an out-of-range or fractional value for an integer field is now an InputError naming the field.
TEST(JobSpecFuzzRegression, IntegerFieldsMustHoldIntegersInRange) {
  EXPECT_NE(ErrorOf(Spec(R"({"num_threads": 1e300})")).find("'num_threads' must be an integer"), std::string::npos);
  EXPECT_NE(ErrorOf(Spec(R"({"max_reg_trials": 3.5})")).find("'max_reg_trials'"), std::string::npos);
  EXPECT_NE(ErrorOf(Spec(R"({"min_num_matches": 4294967296})")).find("'min_num_matches'"), std::string::npos);
  EXPECT_NE(ErrorOf(Spec(R"({"ba": {"max_iterations": -1e20}})")).find("'max_iterations'"), std::string::npos);
  EXPECT_NE(ErrorOf(Spec(R"({"seed": -1})")).find("'seed'"), std::string::npos);
  // In range: read exactly.
  const ReconstructionJob job = JobFromJson(Spec(R"({"num_threads": -2147483648, "seed": 18446744073709551615})"));
  EXPECT_EQ(job.mapper.num_threads, -2147483648LL);
  EXPECT_EQ(job.mapper.seed, 18446744073709551615ULL);
}

// image ids of -1 or 2^32 used to wrap silently to other images' ids.
TEST(JobSpecFuzzRegression, ImageIdsMustBeValidUnsignedIds) {
  EXPECT_NE(ErrorOf(Spec("{}", "[1, -1]")).find("'image_ids'"), std::string::npos);
  EXPECT_NE(ErrorOf(Spec("{}", "[4294967296]")).find("'image_ids'"), std::string::npos);
  EXPECT_NE(ErrorOf(Spec("{}", "[2.5]")).find("'image_ids'"), std::string::npos);
  EXPECT_NE(ErrorOf(Spec("{}", R"({"a": 1})")).find("'image_ids' must be an array"), std::string::npos);
  EXPECT_EQ(JobFromJson(Spec("{}", "[7, 4294967295]")).image_ids, (std::vector<image_t>{7, 4294967295u}));
}

// Loss and solver ids outside their enums were accepted and ran with an undefined loss.
TEST(JobSpecFuzzRegression, EnumFieldsMustBeKnownValues) {
  EXPECT_NE(ErrorOf(Spec(R"({"ba": {"loss": 3}})")).find("'loss' must be in [0, 2]"), std::string::npos);
  EXPECT_NE(ErrorOf(Spec(R"({"ba": {"ceres": {"solver": -1}}})")).find("'solver' must be in [0, 3]"), std::string::npos);
  EXPECT_EQ(JobFromJson(Spec(R"({"ba": {"loss": 1, "ceres": {"solver": 3}}})")).mapper.ba.ceres.solver, BASolver::kDenseSchur);
  EXPECT_EQ(JobFromJson(Spec(R"({"ba": {"loss": 1, "ceres": {"solver": 3}}})")).mapper.ba.loss, LossType::kHuber);
}

}  // namespace
}  // namespace psfm
