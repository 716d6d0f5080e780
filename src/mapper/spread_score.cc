#include "mapper/spread_score.h"

#include <algorithm>

namespace psfm {

double SpreadScore(const Camera& camera, const std::vector<Eigen::Vector2d>& pixels, int num_levels) {
  double score = 0, weight_sum = 0;
  for (int level = 1; level <= num_levels; ++level) {
    const int n = 1 << level;
    std::vector<char> cells(static_cast<size_t>(n) * n, 0);
    for (const Eigen::Vector2d& p : pixels) {
      const int cx = std::clamp(static_cast<int>(p.x() / camera.width * n), 0, n - 1);
      const int cy = std::clamp(static_cast<int>(p.y() / camera.height * n), 0, n - 1);
      cells[static_cast<size_t>(cy) * n + cx] = 1;
    }
    double occupied = 0;
    for (char c : cells) occupied += c;
    score += (1 << level) * occupied / cells.size();
    weight_sum += 1 << level;
  }
  return weight_sum > 0 ? score / weight_sum : 0;
}

}  // namespace psfm
