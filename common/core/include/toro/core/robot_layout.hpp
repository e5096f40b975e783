#pragma once
// The fixed layout of the robot's per-joint and per-contact vectors on every topic. It matches the joint
// order of common/robot/toro.urdf (the model library takes its order from the URDF file order); a process
// that loads the URDF checks the two agree at start-up.
#include <array>
#include <cstddef>
#include <string_view>

namespace toro {

inline constexpr std::size_t kNumJoints = 27;
inline constexpr std::array<std::string_view, kNumJoints> kJointNames = {
    "r_hip_roll",       "r_hip_pitch",     "r_hip_yaw",      "r_knee",          "r_ankle_roll",
    "r_ankle_pitch",    "l_hip_roll",      "l_hip_pitch",    "l_hip_yaw",       "l_knee",
    "l_ankle_roll",     "l_ankle_pitch",   "waist_yaw",      "r_shoulder_pitch", "r_shoulder_roll",
    "r_shoulder_yaw",   "r_elbow",         "r_wrist_yaw",    "r_wrist_roll",    "l_shoulder_pitch",
    "l_shoulder_roll",  "l_shoulder_yaw",  "l_elbow",        "l_wrist_yaw",     "l_wrist_roll",
    "neck_yaw",         "neck_pitch"};

inline constexpr std::size_t kNumContacts = 4;
/// Contact order of every contact array (matches CONTACT_* in idl/Common.idl).
inline constexpr std::array<std::string_view, kNumContacts> kContactNames = {"r_sole", "l_sole", "r_hand", "l_hand"};
/// The URDF frame of each contact (kContactNames order): its point and axes (z = the surface normal) are
/// those of the contact's wrench sensor in RobotState.
inline constexpr std::array<std::string_view, kNumContacts> kContactFrameNames = {
    "r_sole", "l_sole", "r_hand_contact", "l_hand_contact"};

}  // namespace toro
