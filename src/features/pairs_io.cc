#include "features/pairs_io.h"

#include <fstream>
#include <set>
#include <sstream>

#include "core/check.h"

namespace psfm {

ImagePairList ParseImagePairs(std::istream& in, const std::string& source,
                              const std::map<std::string, image_t>& image_id_of_name) {
  ImagePairList pairs;
  std::set<std::pair<image_t, image_t>> seen;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = source + ":" + std::to_string(line_no) + ": ";
    std::istringstream fields(line);
    std::string name1, name2, extra;
    if (!(fields >> name1 >> name2) || (fields >> extra))
      throw InputError(where + "expected \"name1 name2\", got \"" + line + "\"");
    image_t ids[2];
    const std::string* names[2] = {&name1, &name2};
    for (int k = 0; k < 2; ++k) {
      const auto it = image_id_of_name.find(*names[k]);
      if (it == image_id_of_name.end()) throw InputError(where + "unknown image name " + *names[k]);
      ids[k] = it->second;
    }
    if (ids[0] == ids[1]) throw InputError(where + "image " + name1 + " is paired with itself");
    if (seen.emplace(std::min(ids[0], ids[1]), std::max(ids[0], ids[1])).second) pairs.emplace_back(ids[0], ids[1]);
  }
  return pairs;
}

ImagePairList ReadImagePairsFile(const std::string& path, const Database& database) {
  std::ifstream file(path);
  if (!file) throw InputError("pair list " + path + ": cannot open");
  std::map<std::string, image_t> ids;
  for (const ImageRecord& image : database.ReadAllImages()) ids[image.name] = image.image_id;
  return ParseImagePairs(file, "pair list " + path, ids);
}

void WriteImagePairsFile(const std::string& path, const ImagePairList& pairs, const Database& database) {
  std::map<image_t, std::string> names;
  for (const ImageRecord& image : database.ReadAllImages()) names[image.image_id] = image.name;
  std::ofstream file(path);
  if (!file) throw InputError("pair list " + path + ": cannot write");
  for (const auto& [a, b] : pairs) {
    const auto ia = names.find(a), ib = names.find(b);
    if (ia == names.end() || ib == names.end())
      throw InputError("pair list " + path + ": image id " + std::to_string(ia == names.end() ? a : b) +
                       " is not in database " + database.path());
    file << ia->second << ' ' << ib->second << '\n';
  }
  if (!file) throw InputError("pair list " + path + ": write failed");
}

}  // namespace psfm
