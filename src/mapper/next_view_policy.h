// Next-best-view policies (paper section III-A: "the next-best image that observes the largest
// number of resumed 3D points"). A policy is a score per candidate image, higher tried first;
// IncrementalMapperOptions::next_view_policy names the one RankNextImages uses. To add a
// policy, write its score function in next_view_policy.cc and add one line to kPolicies there.
#pragma once

#include <string>
#include <vector>

#include "mapper/mapper_state.h"

namespace psfm {

// Score of an unregistered candidate image in the current state (higher: tried first).
using NextViewScore = double (*)(const MapperState& s, image_t image_id);

// The policy of that name, or nullptr if there is none.
NextViewScore FindNextViewPolicy(const std::string& name);
std::vector<std::string> NextViewPolicyNames();

// "visible_x_spread" (the default): visible points x multi-resolution spread of the visible
// features over the image (6 levels, SpreadScore).
double NextImageScore(const MapperState& s, image_t image_id);

}  // namespace psfm
