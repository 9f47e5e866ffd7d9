// Training-time rig noise: each clip, in each round, posed as if by another rig (README,
// "Codes across rigs"), so that a model's codes do not depend on one rig's rest layout.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/encoder/segments.h"

namespace posetree::encoder {

// Both are standard deviations of constants drawn per clip, per bone and per round: a rotation of
// the bone's direction in the (facing-normalized) pose frame, as a rest pose that places the joint
// otherwise would; a relative change of the bone's length. Zero: off.
struct RigAugmentation {
  double rest_degrees = 0;
  double bone_length = 0;
  bool enabled() const { return rest_degrees > 0 || bone_length > 0; }
};

// The largest values accepted: beyond them the noise is no longer a plausible other rig.
constexpr double kMaxRestDegrees = 45;
constexpr double kMaxBoneLength = 0.5;

// Refuses negative, non-finite or absurd values (over kMaxRestDegrees, over kMaxBoneLength),
// naming the option.
Status validate_rig_augmentation(const RigAugmentation& a);

// `out` (resized to frames x 48): `poses` with every clip's 15 bones turned and scaled by that
// clip's draw for (seed, round), rebuilt from the root outward. The same arguments give the same
// bytes.
void augment_rigs(const float* poses, const std::vector<ClipSpan>& clips, const RigAugmentation& a,
                  std::uint64_t seed, int round, std::vector<float>& out);

}  // namespace posetree::encoder
