#pragma once
// Ā = A J⁻¹ of eq. (8) (paper §II-A, §II-C): the map from the task-space velocity ẋ of eq. (2) to the
// centroidal angular momentum (CAM) l_c = Ā ẋ. No DDS.
//
// Coordinates (paper eq. (1)): (ν_c, q̇) with ν_c = (ẋ_c, ω_b), the CoM velocity and the base (waist,
// pelvis) angular velocity, both in world axes; (ν_c, q̇) = T v with v the model velocity
// (toro/model/model.hpp). In these coordinates
//   A = (angular rows of the centroidal momentum matrix Ag) · T⁻¹            (3 x nv)
// (its CoM-velocity columns are zero up to rounding: the CAM about the CoM does not depend on ẋ_c).
//
// Task space (eq. (2)), rows of ẋ in this order:
//   ν_c                                   6
//   ν of every contact in the given set   6 per sole (ṗ, ω of r_sole / l_sole), 3 per hand (ṗ of the
//                                         point contact r_hand_contact / l_hand_contact), contact order
//   q̇_f of the free joints                one per joint not on the chain of an in-contact contact,
//                                         in joint order
// The chain of a contact is its path to the root minus the joints it shares with another contact's
// path (a leg: hip to ankle; an arm: shoulder to wrist; waist_yaw is shared by the arms and stays free).
// J (m x nv, m = dim ẋ ≤ nv) has identity rows for ν_c, the contact Jacobians in CoM coordinates
// (frameJacobian · T⁻¹) and selection rows for the free joints. With both soles and no hand it is
// square (m = nv = 33); a hand point contact leaves its 6-joint arm 3 redundant motions, J is then
// wide (m < nv) and, as the paper's footnote 2 allows, J⁻¹ is the pseudo-inverse J⁺ = Jᵀ (J Jᵀ)⁻¹:
//   Āᵀ = (J Jᵀ + ε I)⁻¹ J Aᵀ                                                 (regularised lightly)
// J⁺ is never formed. Ā ẋ is then the CAM of the minimum-norm (ν_c, q̇) that realises ẋ, i.e. the arm
// self-motions of the hands in contact (null space of J) are taken as zero; for a square J it is exact.
//
// Real-time: construction allocates (not real-time) and may throw; compute() is real-time safe: no heap
// allocation, no exception, bounded loops (every matrix is preallocated at nv x nv; rows m..nv-1 of
// J and Āᵀ are kept zero, so the solve always has the same size).
#include <toro/core/robot_layout.hpp>
#include <toro/model/model.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <array>
#include <vector>

namespace toro::cam {

/// Model frames of the contacts, in contact order (matches kContactNames).
inline constexpr std::array<const char*, kNumContacts> kContactFrames = {"r_sole", "l_sole", "r_hand_contact",
                                                                         "l_hand_contact"};
/// Rows of ν per contact in ẋ: soles 6-D (surface), hands 3-D (point contacts, paper §IV-A).
inline constexpr std::array<int, kNumContacts> kContactDims = {6, 6, 3, 3};

class CentroidalTaskMap {
 public:
  /// model: floating base with the contact frames above (kept by reference: must outlive the map).
  /// regularization: ε > 0 of the pseudo-inverse. Throws std::invalid_argument otherwise.
  CentroidalTaskMap(const model::Model& model, double regularization);

  /// Evaluates A, J and Āᵀ at q (nq, unit base quaternion) for the contacts marked true. Returns false
  /// when the result is not usable (non-finite q or matrices, failed factorisation). Real-time safe.
  bool compute(const Eigen::Ref<const Eigen::VectorXd>& q,
               const std::array<bool, kNumContacts>& contacts) noexcept;

  /// m = dim ẋ of the last compute().
  int taskDim() const noexcept { return m_; }
  /// nv x nv: rows [0, m) are J of eq. (2), the others zero.
  const Eigen::MatrixXd& jacobian() const noexcept { return J_; }
  /// 3 x nv: A (angular rows of Ag T⁻¹) in (ν_c, q̇) coordinates.
  const Eigen::MatrixXd& momentumMatrix() const noexcept { return A_; }
  /// nv x 3: Āᵀ; row i is the CAM per unit ẋ_i (rows [0, m) used, the others zero).
  const Eigen::MatrixXd& abarTransposed() const noexcept { return AbarT_; }
  /// First row of contact c in ẋ, -1 if c was not in the contact set.
  int contactRow(int c) const noexcept { return contact_row_[static_cast<std::size_t>(c)]; }
  /// Row of joint j in ẋ (q̇_f), -1 if j is on the chain of an in-contact contact.
  int freeJointRow(int j) const noexcept { return free_row_[static_cast<std::size_t>(j)]; }
  /// Model joint indices of the chain of contact c (sorted).
  const std::vector<int>& chain(int c) const noexcept { return chain_[static_cast<std::size_t>(c)]; }
  /// Kinematics of the last compute() (FK, CoM, Ag).
  const model::Data& data() const noexcept { return data_; }

 private:
  const model::Model& model_;
  model::Data data_;
  double eps_;
  int nv_, n_;
  std::array<int, kNumContacts> frame_{};
  std::array<std::vector<int>, kNumContacts> chain_;
  std::array<int, kNumContacts> contact_row_{};
  std::vector<int> free_row_;
  std::vector<char> on_chain_;
  int m_ = 0;

  Eigen::MatrixXd J6_;     // 6 x nv, frame Jacobian workspace
  Eigen::MatrixXd J_;      // nv x nv
  Eigen::MatrixXd A_;      // 3 x nv
  Eigen::MatrixXd G_;      // nv x nv, J Jᵀ + ε I
  Eigen::MatrixXd AbarT_;  // nv x 3
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace toro::cam
