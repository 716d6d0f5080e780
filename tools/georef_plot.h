// Residual plots of a geo-referencing report (paper Fig. 15): one SVG per axis with a bar per
// check point (control points in a second colour) and +-1 GSD reference lines, plus one chart
// with the X, Y, Z bars grouped per point. GPS mode: per-image residuals as scatter series.
#pragma once

#include <string>
#include <vector>

#include "georef/georeference.h"

namespace psfm::cli {

// Writes residuals_x.svg, residuals_y.svg, residuals_z.svg and residuals_xyz.svg into dir
// (which must exist); returns the paths written.
std::vector<std::string> WriteGeoreferencePlots(const GeoreferenceReport& report, const std::string& dir);

}  // namespace psfm::cli
