// The cycle-following driver: its Eq. 2.7 feed-forward coefficients, folded once from the
// calibration (the per-step PI law is inline in driver.hpp, as it runs every internal step).
#include "plant/driver.hpp"

#include <algorithm>
#include <cmath>

namespace hhv::plant {

Driver::Driver(const DriverParams& params, const hhv::model::Calibration<double>& model)
    : params_(params),
      inertia_Nm_per_m_s2_((0.5 * model.vehicle_mass_kg * model.wheel_radius_m * model.wheel_radius_m +
                            model.wheel_inertia_kg_m2) /
                           model.wheel_radius_m),  // Eq. 2.7 with ω̇w = a/r (Eq. 2.6)
      drag_Nm_per_m2_s2_(0.25 * model.air_density_kg_m3 * model.drag_coefficient *
                         model.frontal_area_m2 * model.wheel_radius_m),  // Eq. 2.7, ωw = v/r
      road_Nm_(0.5 * model.vehicle_mass_kg * model.gravity_m_s2 * model.wheel_radius_m *
               (model.rolling_resistance_coefficient + std::sin(model.road_incline_rad))) {}

}  // namespace hhv::plant
