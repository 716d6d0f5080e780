// The stages before the match graph (extract, pairs, match) as separate steps on shard files,
// for a cluster run that spreads extraction and matching over job arrays (the Slurm executor,
// tools/executor_slurm_prepare.cc). Files under <output>/shards/:
//   extract/NNNNN.shard  the described images of extraction shard NNNNN: a contiguous slice of
//                        the sorted image names (ShardSlice)
//   pairs.txt            the selected pairs (COLMAP match_list format), one pair-selection step
//   match/NNNNN.shard    the verified pairs of match shard NNNNN: a slice of the sorted pairs
// An element reads the database only (kImmutable) and writes its shard (features/shard_io.h);
// the gather steps import every shard in shard order into the database, which gives the
// database of the threaded pipeline (same image and camera ids, keypoints, descriptors,
// matches and two-view geometries), whichever node ran which shard.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "features/pairs_io.h"
#include "features/shard_io.h"
#include "parallel/pipeline.h"

namespace psfm {

// [begin, end) of shard `index` of `num_shards` over n items: index * n / num_shards.. .
std::pair<size_t, size_t> ShardSlice(size_t n, size_t num_shards, size_t index);

std::string ExtractShardPath(const std::string& output_dir, size_t index);
std::string MatchShardPath(const std::string& output_dir, size_t index);
std::string PairsPath(const std::string& output_dir);

// Describes the images `names` (relative to options.image_dir) on options.num_threads threads
// and writes them to ExtractShardPath(index). Returns the shard's info.
ShardInfo RunExtractShard(const PipelineOptions& options, const std::vector<std::string>& names, size_t index,
                          const ProgressCallback& progress = {});

// Imports extraction shards 0..num_shards-1 into the database in order (images already there
// are kept). The record "extract" (time: the longest element + the gather) and the warnings.
// Throws InputError naming a missing shard (nothing is imported then).
StageRecord GatherExtractShards(const PipelineOptions& options, Database* database, size_t num_shards,
                                std::vector<std::string>* warnings);

// The pair selection of the pipeline: vocabulary-tree retrieval, plus GPS neighbours when
// options.gps_pairs and >= 2 images have GPS. *summary: one line for the stage record.
ImagePairList SelectPipelinePairs(const PipelineOptions& options, const Database& database,
                                  const ProgressCallback& progress, std::string* summary);

// The pairs of PairsPath as match shards see them: normalised (id1 < id2), unique, sorted.
ImagePairList ReadSortedPairs(const std::string& output_dir, const Database& database);

// Matches and verifies `pairs` (a slice of ReadSortedPairs) reading the database only, and
// writes them to MatchShardPath(index).
ShardInfo RunMatchShard(const PipelineOptions& options, const Database& database, const ImagePairList& pairs,
                        size_t index, const ProgressCallback& progress = {});

// Imports match shards 0..num_shards-1 into the database in order (one transaction per shard;
// pairs already verified are kept). The record "match". Throws InputError naming a missing shard.
StageRecord GatherMatchShards(const PipelineOptions& options, Database* database, size_t num_shards);

}  // namespace psfm
