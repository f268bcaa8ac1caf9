// The estimator of the external wrench the controller runs, chosen at construction: the momentum
// observer (eq. 9-10), the momentum Kalman filter or the IMU fusion, held in place (std::variant, no
// heap in update). The controller and the planner do not know which one runs.
#pragma once

#include <cstdint>
#include <optional>
#include <variant>

#include "parasafe/fusion.hpp"
#include "parasafe/kalman.hpp"
#include "parasafe/momentum.hpp"

namespace parasafe {

// The order of Python's control.estimators.ESTIMATORS
enum class EstimatorKind : std::int8_t { kMomentum = 0, kKalman = 1, kFusion = 2 };

class Estimator {
 public:
  explicit Estimator(const MomentumObserver& e) : impl_(e) {}
  explicit Estimator(const MomentumKalman& e) : impl_(e) {}
  explicit Estimator(const ImuFusion& e) : impl_(e) {}

  EstimatorKind kind() const { return static_cast<EstimatorKind>(impl_.index()); }
  bool uses_imu() const { return kind() == EstimatorKind::kFusion; }
  void reset();
  // One cycle (see each estimator): this cycle's model state, the motor wrench F_m = J_xqa^-T tau,
  // the time h since the previous update (s), the IMU sample (nullptr: none) and the encoders' time
  // stamp t (s); only the fusion uses the last two. Returns F^ (N, N, Nm).
  const Vec3& update(const ModelState& st, const Vec3& F_m, double h, const ImuSample* imu = nullptr,
                     std::optional<double> t = std::nullopt);
  const Vec3& F_hat() const;
  double lag_s() const;  // s, how far behind the newest encoder sample F^ is (the fusion's IMU latency; else 0)

  // The estimator itself (nullptr if another kind runs).
  const MomentumObserver* momentum() const { return std::get_if<MomentumObserver>(&impl_); }
  const MomentumKalman* kalman() const { return std::get_if<MomentumKalman>(&impl_); }
  const ImuFusion* fusion() const { return std::get_if<ImuFusion>(&impl_); }

 private:
  std::variant<MomentumObserver, MomentumKalman, ImuFusion> impl_;
};

}  // namespace parasafe
