// Image pair lists in COLMAP's match_list format: one "name1 name2" line per pair (image
// names as in the database, no spaces), '#' comments and blank lines ignored. Written by the
// pair selection (`psfm pairs`) and read by `psfm match --pairs`.
#pragma once

#include <istream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/types.h"
#include "features/database.h"

namespace psfm {

using ImagePairList = std::vector<std::pair<image_t, image_t>>;

// Parses a pair list from `in`; `source` names it in errors ("file:line: ..."). Throws
// InputError for a line without exactly two names, an unknown name or a self pair. Keeps the
// order of the file; duplicates (in either order) are dropped after their first occurrence.
ImagePairList ParseImagePairs(std::istream& in, const std::string& source,
                              const std::map<std::string, image_t>& image_id_of_name);

// Reads a pair list file against the images of `database`.
ImagePairList ReadImagePairsFile(const std::string& path, const Database& database);

// Writes "name1 name2" lines for the pairs (ids resolved through `database`). Throws InputError
// if the file cannot be written or an id is unknown.
void WriteImagePairsFile(const std::string& path, const ImagePairList& pairs, const Database& database);

}  // namespace psfm
