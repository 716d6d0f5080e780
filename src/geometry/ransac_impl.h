// Implementation of Ransac() declared in geometry/ransac.h (written by the geometry kernels).
#pragma once
