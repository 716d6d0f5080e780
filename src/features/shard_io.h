// Shard files of the stages before the match graph when they run on many nodes (the Slurm
// executor): an extraction shard holds described images (DescribeImages), a match shard
// verified pairs (MatchAndVerifyPairs with a sink). A node writes its shard, never the shared
// database (SQLite's WAL does not work over network file systems); one gather step imports
// the shards into the database in shard order.
//
// Format (little-endian, as the writing machine): a magic line ("psfm extract shard 1\n" or
// "psfm match shard 1\n"), the element's wall time (f64) and peak memory (u64), the count
// (u64), the records, and the end mark "end\n" (a truncated file is an error, never a short
// shard). Written to a temporary name in the same folder and renamed when complete, so a
// shard file exists only complete.
#pragma once

#include <string>
#include <vector>

#include "features/extraction.h"
#include "features/matcher.h"

namespace psfm {

struct ShardInfo {
  double seconds = 0;            // wall time of the element that wrote it
  size_t peak_memory_bytes = 0;  // its peak memory
};

// Both throw InputError when the file cannot be written (the temporary file is removed).
void WriteExtractionShard(const std::string& path, const std::vector<DescribedImage>& images, const ShardInfo& info);
void WriteMatchShard(const std::string& path, const std::vector<VerifiedPair>& pairs, const ShardInfo& info);

// Both throw InputError naming the file when it is missing, truncated or not such a shard.
std::vector<DescribedImage> ReadExtractionShard(const std::string& path, ShardInfo* info = nullptr);
std::vector<VerifiedPair> ReadMatchShard(const std::string& path, ShardInfo* info = nullptr);

}  // namespace psfm
