// The four pose feature types the tree stage compares exemplars by (seed §3.2.1).
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include "posetree/core/skeleton16.h"

namespace posetree {

enum class FeatureType { kCoordinates = 0, kJ2JD = 1, kB2BA = 2, kB2PA = 3 };
constexpr int kFeatureTypeCount = 4;
constexpr std::array<std::string_view, kFeatureTypeCount> kFeatureTypeNames = {
    "coordinates", "j2jd", "b2ba", "b2pa"};

// Dimensions: 48 coordinates, 120 joint pairs, 105 bone pairs, 22 bone-plane pairs.
int feature_dimension(FeatureType type);

// Features of one normalized pose (48 floats), each type scaled into [-1, 1] by a fixed constant
// (coordinates / 1 m, distances / 1.8 m, angles / pi, bone-plane angles / (pi/2)), so the scale
// does not depend on the data set. B2PA is asin(sin(plane corner) * sin(bone-plane angle)).
void pose_features(const float* pose48, FeatureType type, float* out);

// Features of many poses: rows x feature_dimension(type), row-major.
std::vector<float> features_of(const std::vector<const float*>& poses, FeatureType type);

}  // namespace posetree
