#include "parasafe/estimator.hpp"

namespace parasafe {

// std::get_if instead of std::visit / std::get: no path that could throw bad_variant_access

void Estimator::reset() {
  if (auto* f = std::get_if<ImuFusion>(&impl_)) f->reset();
  if (auto* k = std::get_if<MomentumKalman>(&impl_)) k->reset();
  if (auto* m = std::get_if<MomentumObserver>(&impl_)) m->reset();
}

const Vec3& Estimator::update(const ModelState& st, const Vec3& F_m, double h, const ImuSample* imu,
                              std::optional<double> t) {
  if (auto* f = std::get_if<ImuFusion>(&impl_)) return f->update(st, F_m, h, imu, t);
  if (auto* k = std::get_if<MomentumKalman>(&impl_)) return k->update(st, F_m, h);
  return std::get_if<MomentumObserver>(&impl_)->update(st, F_m, h);
}

const Vec3& Estimator::F_hat() const {
  if (const ImuFusion* f = fusion()) return f->F_hat();
  if (const MomentumKalman* k = kalman()) return k->F_hat();
  return momentum()->F_hat();
}

double Estimator::lag_s() const {
  const ImuFusion* f = fusion();
  return f != nullptr ? f->lag_s() : 0.0;
}

}  // namespace parasafe
