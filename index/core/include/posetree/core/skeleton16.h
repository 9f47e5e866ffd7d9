// The unified 16-joint model every pose is expressed in, and its standard bone lengths.
#pragma once

#include <array>
#include <string_view>

namespace posetree {

constexpr int kJointCount = 16;
constexpr int kBoneCount = 15;
constexpr int kPoseFloats = kJointCount * 3;

enum Joint : int {
  kRoot = 0,
  kSpine = 1,  // the chest: where the spine branches to the neck and the arms
  kNeck = 2,
  kHead = 3,
  kLShoulder = 4,
  kLElbow = 5,
  kLWrist = 6,
  kRShoulder = 7,
  kRElbow = 8,
  kRWrist = 9,
  kLHip = 10,
  kLKnee = 11,
  kLAnkle = 12,
  kRHip = 13,
  kRKnee = 14,
  kRAnkle = 15,
};

// Names as written in joint-map files and messages: "root", "spine", "neck", ...
constexpr std::array<std::string_view, kJointCount> kJointNames = {
    "root",    "spine",   "neck",  "head",   "l_shoulder", "l_elbow", "l_wrist", "r_shoulder",
    "r_elbow", "r_wrist", "l_hip", "l_knee", "l_ankle",    "r_hip",   "r_knee",  "r_ankle"};

// Parent of each joint; bone j (j >= 1) runs from kJointParent[j] to j. Parents precede children.
constexpr std::array<int, kJointCount> kJointParent = {-1, 0, 1, 2,  2,  4, 5,  2,
                                                       7,  8, 0, 10, 11, 0, 13, 14};

// Each joint's left/right counterpart (itself on the midline): a pose's mirror puts at joint j
// the position of joint kMirrorJoint[j] with x negated, so its left stays along +x.
constexpr std::array<int, kJointCount> kMirrorJoint = {0, 1, 2,  3,  7,  8,  9,  4,
                                                       5, 6, 13, 14, 15, 10, 11, 12};

// Standard length in metres of the bone ending at each joint (index 0 unused). See README.
constexpr std::array<double, kJointCount> kStandardBoneLength = {
    0.0,    // root
    0.300,  // root -> spine (waist to chest)
    0.200,  // spine -> neck
    0.150,  // neck -> head
    0.190,  // neck -> l_shoulder
    0.280,  // l_shoulder -> l_elbow
    0.250,  // l_elbow -> l_wrist
    0.190,  // neck -> r_shoulder
    0.280,  // r_shoulder -> r_elbow
    0.250,  // r_elbow -> r_wrist
    0.110,  // root -> l_hip
    0.420,  // l_hip -> l_knee
    0.410,  // l_knee -> l_ankle
    0.110,  // root -> r_hip
    0.420,  // r_hip -> r_knee
    0.410,  // r_knee -> r_ankle
};

// The standard skeleton's rest pose, a T-pose (Y up, facing +z, its left along +x): the unit
// direction of the bone ending at each joint (index 0 unused). Retargeting maps every rig's rest
// pose onto it. The hips sit below the waist, as a pelvis does.
constexpr std::array<std::array<double, 3>, kJointCount> kTPoseDirection = {{
    {0, 0, 0},        // root
    {0, 1, 0},        // root -> spine
    {0, 1, 0},        // spine -> neck
    {0, 1, 0},        // neck -> head
    {1, 0, 0},        // neck -> l_shoulder
    {1, 0, 0},        // l_shoulder -> l_elbow
    {1, 0, 0},        // l_elbow -> l_wrist
    {-1, 0, 0},       // neck -> r_shoulder
    {-1, 0, 0},       // r_shoulder -> r_elbow
    {-1, 0, 0},       // r_elbow -> r_wrist
    {0.6, -0.8, 0},   // root -> l_hip
    {0, -1, 0},       // l_hip -> l_knee
    {0, -1, 0},       // l_knee -> l_ankle
    {-0.6, -0.8, 0},  // root -> r_hip
    {0, -1, 0},       // r_hip -> r_knee
    {0, -1, 0},       // r_knee -> r_ankle
}};

// Index of a joint name ("l_knee"), or -1.
int joint_index(std::string_view name);

}  // namespace posetree
