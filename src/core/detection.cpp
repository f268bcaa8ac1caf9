#include "parasafe/detection.hpp"

namespace parasafe {

Detector::Detector(const DetectionConfig& config, double dt)
    : thresholds_(config.thresholds), squeeze_(config.quasi_static, dt) {}

void Detector::reset() {
  squeeze_.reset();
  out_ = Detection();
}

const Detection& Detector::update(const Vec3& F_hat, const ModelState& st, const Vec3& xd_d, const Vec3& xdd_d) {
  out_.eps_r = eps_r(thresholds_, xd_d, xdd_d);
  out_.eps_g = eps_g(thresholds_, out_.eps_r);
  out_.squeeze = squeeze_.update(F_hat, st, xdd_d);
  out_.transient = exceeds(F_hat, out_.eps_r);
  out_.gross = exceeds(F_hat, out_.eps_g);
  out_.quasi_static = out_.squeeze.loaded;
  out_.chain = out_.squeeze.chain;
  return out_;
}

}  // namespace parasafe
