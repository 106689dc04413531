// nanobind bindings of the forceguide core: module forceguide._core.
//
// Speed matters here (a control tick through Python should cost a few microseconds), so the
// hot path takes bound C++ objects (Frame) and returns a reference to the controller's own
// Command, and per-wheel arrays are numpy views on the C++ storage rather than fresh copies.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <vector>

#include <cmath>
#include <string>

#include "forceguide/controller.hpp"
#include "forceguide/event_driver.hpp"
#include "forceguide/filters.hpp"

namespace nb = nanobind;
using namespace nb::literals;
namespace fg = forceguide;

namespace {

using Vector = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using Matrix = nb::ndarray<nb::numpy, double, nb::ndim<2>>;
using InputVector = nb::ndarray<const double, nb::ndim<1>, nb::device::cpu>;
using InputMatrix = nb::ndarray<const double, nb::ndim<2>, nb::device::cpu>;

// ---------------------------------------------------------------------------- array helpers

/// A writable numpy view of four doubles owned by the Python object `owner`.
Vector wheel_view(fg::WheelArray& values, nb::handle owner) {
  return Vector(values.data(), {fg::kNumWheels}, owner);
}

/// A numpy array owning fresh zeroed storage.
template <typename Array>
Array new_array(std::initializer_list<size_t> shape) {
  size_t count = 1;
  for (size_t n : shape) count *= n;
  double* data = new double[count]();
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Array(data, shape, owner);
}

/// A per-cell field of the map as an (n, n) array indexed [iy, ix] (a copy).
Matrix grid_copy(const fg::OccupancyMap& map, const std::vector<float>& field) {
  const size_t n = static_cast<size_t>(map.cells_per_side());
  Matrix out = new_array<Matrix>({n, n});
  for (size_t k = 0; k < n * n; ++k) out.data()[k] = field[k];
  return out;
}

/// Four values from a numpy array or any sequence; ValueError naming `field` on a wrong length
/// or, with require_finite, on a NaN or infinite value.
fg::WheelArray to_wheel_array(nb::handle h, const char* field, bool require_finite) {
  fg::WheelArray out{};
  InputVector array;
  if (nb::try_cast(h, array, false)) {
    if (array.shape(0) != fg::kNumWheels)
      throw nb::value_error((std::string(field) + ": expected 4 values (one per wheel), got " +
                             std::to_string(array.shape(0))).c_str());
    for (size_t i = 0; i < fg::kNumWheels; ++i) out[i] = array.data()[i * array.stride(0)];
  } else {
    if (!nb::isinstance<nb::sequence>(h) || nb::isinstance<nb::str>(h))
      throw nb::value_error((std::string(field) + ": expected a sequence of 4 numbers").c_str());
    const size_t n = nb::len(h);
    if (n != fg::kNumWheels)
      throw nb::value_error((std::string(field) + ": expected 4 values (one per wheel), got " +
                             std::to_string(n)).c_str());
    for (size_t i = 0; i < n; ++i) {
      double value = 0.0;
      if (!nb::try_cast(h[i], value))
        throw nb::value_error((std::string(field) + "[" + std::to_string(i) + "] is not a number").c_str());
      out[i] = value;
    }
  }
  if (require_finite) {
    for (size_t i = 0; i < fg::kNumWheels; ++i)
      if (!std::isfinite(out[i]))
        throw nb::value_error((std::string(field) + "[" + std::to_string(i) + "] is " +
                               std::to_string(out[i]) + ": must be finite").c_str());
  }
  return out;
}

double checked_dt(double dt) {
  if (!(std::isfinite(dt) && dt > 0.0))
    throw nb::value_error(("dt must be finite and > 0 (got " + std::to_string(dt) + ")").c_str());
  return dt;
}

const fg::Wrench& checked_wrench(const fg::Wrench& w) {
  const char* names[3] = {"wrench.fx", "wrench.fy", "wrench.tz"};
  const double values[3] = {w.fx, w.fy, w.tz};
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(values[i]))
      throw nb::value_error((std::string(names[i]) + " must be finite").c_str());
  return w;
}

const fg::Twist& checked_twist(const fg::Twist& t) {
  if (!(std::isfinite(t.vx) && std::isfinite(t.vy) && std::isfinite(t.wz)))
    throw nb::value_error("twist: vx, vy and wz must be finite");
  return t;
}

fg::Frame checked_frame(nb::handle torque, nb::handle angle, nb::handle speed) {
  fg::Frame f;
  f.steer_torque = to_wheel_array(torque, "steer_torque", true);
  f.steer_angle = to_wheel_array(angle, "steer_angle", true);
  f.wheel_speed = to_wheel_array(speed, "wheel_speed", true);
  return f;
}

/// A (N, 4) input matrix, checked for shape, as a lambda giving element (row, wheel).
struct MatrixReader {
  InputMatrix m;
  double operator()(size_t row, size_t col) const {
    return m.data()[row * m.stride(0) + col * m.stride(1)];
  }
};

MatrixReader wheel_matrix(const InputMatrix& m, size_t rows, const char* field) {
  if (m.shape(0) != rows || m.shape(1) != fg::kNumWheels)
    throw nb::value_error((std::string(field) + ": expected shape (" + std::to_string(rows) +
                           ", 4), got (" + std::to_string(m.shape(0)) + ", " +
                           std::to_string(m.shape(1)) + ")").c_str());
  return MatrixReader{m};
}

// ------------------------------------------------------------------- Controller.run (batch)

/// Runs the controller over N samples: the replay's fast path. The dt of row k is t[k]-t[k-1];
/// row 0 uses dt0 (default t[1]-t[0]). Bad rows behave as in step(): a fault flag, no throw.
nb::dict run_controller(fg::Controller& controller, const InputVector& t, const InputMatrix& torque,
                        const InputMatrix& angle, const InputMatrix& speed, nb::object dt0_obj) {
  const size_t n = t.shape(0);
  const MatrixReader tq = wheel_matrix(torque, n, "steer_torque");
  const MatrixReader an = wheel_matrix(angle, n, "steer_angle");
  const MatrixReader sp = wheel_matrix(speed, n, "wheel_speed");
  auto time = [&t](size_t k) { return t.data()[k * t.stride(0)]; };
  double dt0 = 1e-3;
  if (!dt0_obj.is_none()) dt0 = nb::cast<double>(dt0_obj);
  else if (n >= 2) dt0 = time(1) - time(0);

  const char* scalar_names[] = {"t", "fx", "fy", "tz", "mode", "vx", "vy", "wz", "user_vx", "user_vy",
                                "user_wz", "odom_vx", "odom_vy", "odom_wz", "goal_rho",
                                "goal_gamma", "goal_x", "goal_y", "faults", "status"};
  const char* wheel_names[] = {"torque_filtered", "torque_net", "inertial_force", "rolling_force",
                               "steer_cmd", "wheel_speed_cmd"};
  constexpr size_t kScalars = sizeof(scalar_names) / sizeof(scalar_names[0]);
  constexpr size_t kWheelColumns = sizeof(wheel_names) / sizeof(wheel_names[0]);
  Vector scalars[kScalars];
  Matrix wheels[kWheelColumns];
  for (size_t j = 0; j < kScalars; ++j) scalars[j] = new_array<Vector>({n});
  for (size_t j = 0; j < kWheelColumns; ++j) wheels[j] = new_array<Matrix>({n, fg::kNumWheels});

  {
    nb::gil_scoped_release release;
    fg::Frame frame;
    for (size_t k = 0; k < n; ++k) {
      for (size_t i = 0; i < fg::kNumWheels; ++i) {
        frame.steer_torque[i] = tq(k, i);
        frame.steer_angle[i] = an(k, i);
        frame.wheel_speed[i] = sp(k, i);
      }
      const double dt = k == 0 ? dt0 : time(k) - time(k - 1);
      const fg::Command& c = controller.step(frame, dt);
      const double row[kScalars] = {
          time(k), c.estimate.wrench.fx, c.estimate.wrench.fy, c.estimate.wrench.tz,
          static_cast<double>(c.mode), c.twist.vx, c.twist.vy, c.twist.wz, c.user_twist.vx,
          c.user_twist.vy, c.user_twist.wz, c.odometry.vx, c.odometry.vy, c.odometry.wz,
          c.goal.rho, c.goal.gamma, c.goal.point.x, c.goal.point.y,
          static_cast<double>(c.faults), static_cast<double>(c.status)};
      for (size_t j = 0; j < kScalars; ++j) scalars[j].data()[k] = row[j];
      const fg::WheelArray* per_wheel[kWheelColumns] = {
          &c.estimate.torque_filtered, &c.estimate.torque_net, &c.estimate.inertial_force,
          &c.estimate.rolling_force, &c.wheels.steer_angle, &c.wheels.wheel_speed};
      for (size_t j = 0; j < kWheelColumns; ++j)
        for (size_t i = 0; i < fg::kNumWheels; ++i)
          wheels[j].data()[k * fg::kNumWheels + i] = (*per_wheel[j])[i];
    }
  }
  nb::dict out;
  for (size_t j = 0; j < kScalars; ++j) out[scalar_names[j]] = scalars[j];
  for (size_t j = 0; j < kWheelColumns; ++j) out[wheel_names[j]] = wheels[j];
  return out;
}

// ------------------------------------------------------------------------------- bindings

void bind_types(nb::module_& m) {
  nb::enum_<fg::Mode>(m, "Mode", nb::is_arithmetic(), "Locomotion mode (thesis section 4.4).")
      .value("FORWARD", fg::Mode::kForward, "Mode 1: ICR on the lateral axis (vx, wz)")
      .value("LATERAL", fg::Mode::kLateral, "Mode 2: ICR on the longitudinal axis (vy, wz)")
      .value("ROTATION", fg::Mode::kRotation, "Mode 3: ICR at the centre (wz)");
  nb::enum_<fg::FilterKind>(m, "FilterKind")
      .value("CHEBYSHEV1", fg::FilterKind::kChebyshev1)
      .value("BUTTERWORTH", fg::FilterKind::kButterworth);

  nb::class_<fg::Pose>(m, "Pose", "Pose of P in the odometry frame [m, m, rad].")
      .def("__init__", [](fg::Pose* p, double x, double y, double yaw) { new (p) fg::Pose{x, y, yaw}; },
           "x"_a = 0.0, "y"_a = 0.0, "yaw"_a = 0.0)
      .def_rw("x", &fg::Pose::x)
      .def_rw("y", &fg::Pose::y)
      .def_rw("yaw", &fg::Pose::yaw);
  nb::class_<fg::Vec2>(m, "Vec2", "A point or vector of the robot frame [m].")
      .def(nb::init<>())
      .def("__init__", [](fg::Vec2* v, double x, double y) { new (v) fg::Vec2{x, y}; }, "x"_a, "y"_a)
      .def_rw("x", &fg::Vec2::x)
      .def_rw("y", &fg::Vec2::y)
      .def("__repr__", [](const fg::Vec2& v) {
        return "Vec2(x=" + std::to_string(v.x) + ", y=" + std::to_string(v.y) + ")";
      });
  nb::class_<fg::Twist>(m, "Twist", "Planar twist at P in the robot frame [m/s, m/s, rad/s].")
      .def("__init__", [](fg::Twist* t, double vx, double vy, double wz) { new (t) fg::Twist{vx, vy, wz}; },
           "vx"_a = 0.0, "vy"_a = 0.0, "wz"_a = 0.0)
      .def_rw("vx", &fg::Twist::vx)
      .def_rw("vy", &fg::Twist::vy)
      .def_rw("wz", &fg::Twist::wz)
      .def("__repr__", [](const fg::Twist& t) {
        return "Twist(vx=" + std::to_string(t.vx) + ", vy=" + std::to_string(t.vy) +
               ", wz=" + std::to_string(t.wz) + ")";
      });
  nb::class_<fg::Wrench>(m, "Wrench", "Planar wrench at P in the robot frame [N, N, N m].")
      .def("__init__", [](fg::Wrench* w, double fx, double fy, double tz) { new (w) fg::Wrench{fx, fy, tz}; },
           "fx"_a = 0.0, "fy"_a = 0.0, "tz"_a = 0.0)
      .def_rw("fx", &fg::Wrench::fx)
      .def_rw("fy", &fg::Wrench::fy)
      .def_rw("tz", &fg::Wrench::tz)
      .def("__repr__", [](const fg::Wrench& w) {
        return "Wrench(fx=" + std::to_string(w.fx) + ", fy=" + std::to_string(w.fy) +
               ", tz=" + std::to_string(w.tz) + ")";
      });

  nb::class_<fg::Frame>(m, "Frame",
                        "One sample of wheel states: steer_torque [N m] (actuator on wheel, about +z), "
                        "steer_angle [rad], wheel_speed [rad/s], four values each in wheel order. "
                        "Attributes are writable numpy views.")
      .def("__init__",
           [](fg::Frame* f, nb::handle torque, nb::handle angle, nb::handle speed) {
             new (f) fg::Frame{};
             if (!torque.is_none()) f->steer_torque = to_wheel_array(torque, "steer_torque", false);
             if (!angle.is_none()) f->steer_angle = to_wheel_array(angle, "steer_angle", false);
             if (!speed.is_none()) f->wheel_speed = to_wheel_array(speed, "wheel_speed", false);
           },
           "steer_torque"_a = nb::none(), "steer_angle"_a = nb::none(), "wheel_speed"_a = nb::none())
      .def_prop_rw("steer_torque",
                   [](nb::handle self) { return wheel_view(nb::cast<fg::Frame&>(self).steer_torque, self); },
                   [](fg::Frame& f, nb::handle v) { f.steer_torque = to_wheel_array(v, "steer_torque", false); })
      .def_prop_rw("steer_angle",
                   [](nb::handle self) { return wheel_view(nb::cast<fg::Frame&>(self).steer_angle, self); },
                   [](fg::Frame& f, nb::handle v) { f.steer_angle = to_wheel_array(v, "steer_angle", false); })
      .def_prop_rw("wheel_speed",
                   [](nb::handle self) { return wheel_view(nb::cast<fg::Frame&>(self).wheel_speed, self); },
                   [](fg::Frame& f, nb::handle v) { f.wheel_speed = to_wheel_array(v, "wheel_speed", false); });

  nb::class_<fg::WheelCommand>(m, "WheelCommand", "Per-wheel set points: steer_angle [rad], wheel_speed [rad/s].")
      .def(nb::init<>())
      .def_prop_ro("steer_angle",
                   [](nb::handle self) { return wheel_view(nb::cast<fg::WheelCommand&>(self).steer_angle, self); })
      .def_prop_ro("wheel_speed",
                   [](nb::handle self) { return wheel_view(nb::cast<fg::WheelCommand&>(self).wheel_speed, self); });

  nb::class_<fg::Icr>(m, "Icr", "ICR on the unit sphere: (x, y, z) ~ (-vy, vx, wz*length_scale), eta = norm [m/s].")
      .def(nb::init<>())
      .def_rw("x", &fg::Icr::x)
      .def_rw("y", &fg::Icr::y)
      .def_rw("z", &fg::Icr::z)
      .def_rw("eta", &fg::Icr::eta)
      .def("planar",
           [](const fg::Icr& icr, double length_scale) -> nb::object {
             fg::Vec2 p;
             if (!icr.planar(length_scale, p)) return nb::none();
             return nb::make_tuple(p.x, p.y);
           },
           "length_scale"_a, "The planar ICR (x, y) [m], or None for a pure translation.");
}

void bind_geometry(nb::module_& m) {
  nb::class_<fg::WheelGeometry>(m, "WheelGeometry",
                                "One AZIMUT wheel: steering axis A_i (axis_x, axis_y) [m], arm L_arm [m] "
                                "along the axle on side arm_side (+1 left of the rolling direction), "
                                "steering range [steer_min, steer_max] [rad].")
      .def(nb::init<>())
      .def("__init__",
           [](fg::WheelGeometry* w, double axis_x, double axis_y, double arm, double arm_side,
              double steer_min, double steer_max) {
             new (w) fg::WheelGeometry{{axis_x, axis_y}, arm, arm_side, steer_min, steer_max};
           },
           "axis_x"_a, "axis_y"_a, "arm"_a, "arm_side"_a, "steer_min"_a, "steer_max"_a)
      .def_prop_rw("axis_x", [](const fg::WheelGeometry& w) { return w.axis.x; },
                   [](fg::WheelGeometry& w, double v) { w.axis.x = v; })
      .def_prop_rw("axis_y", [](const fg::WheelGeometry& w) { return w.axis.y; },
                   [](fg::WheelGeometry& w, double v) { w.axis.y = v; })
      .def_rw("arm", &fg::WheelGeometry::arm)
      .def_rw("arm_side", &fg::WheelGeometry::arm_side)
      .def_rw("steer_min", &fg::WheelGeometry::steer_min)
      .def_rw("steer_max", &fg::WheelGeometry::steer_max)
      .def("contact_point", [](const fg::WheelGeometry& w, double beta) { return fg::contact_point(w, beta); },
           "beta"_a, "Ground contact B_i [m] for steering angle beta [rad].");

  nb::class_<fg::Geometry>(m, "Geometry", "Platform geometry: four wheels in order FL, RL, RR, FR, wheel_radius [m].")
      .def(nb::init<>())
      .def_prop_rw(
          "wheels",
          [](nb::handle self) {  // references into this Geometry, so g.wheels[0].arm = x works
            fg::Geometry& g = nb::cast<fg::Geometry&>(self);
            nb::list wheels;
            for (auto& w : g.wheels) wheels.append(nb::cast(&w, nb::rv_policy::reference_internal, self));
            return nb::tuple(wheels);
          },
          [](fg::Geometry& g, nb::sequence wheels) {
            if (nb::len(wheels) != fg::kNumWheels)
              throw nb::value_error("Geometry.wheels: expected 4 WheelGeometry");
            for (size_t i = 0; i < fg::kNumWheels; ++i) g.wheels[i] = nb::cast<fg::WheelGeometry>(wheels[i]);
          })
      .def_rw("wheel_radius", &fg::Geometry::wheel_radius)
      .def("validate", &fg::Geometry::validate);
  m.def("azimut3_geometry", &fg::azimut3_geometry, "The AZIMUT-3 geometry of the thesis (L_arm corrected to 0.0903 m).");
  m.def("square_geometry", &fg::square_geometry, "l_diag"_a, "alpha"_a, "arm"_a, "wheel_radius"_a,
        "steer_min"_a, "steer_max"_a, "Axes at l_diag (cos alpha_i, sin alpha_i), contacts outboard.");
}

void bind_params(nb::module_& m) {
  nb::class_<fg::WrenchEstimatorParams>(m, "WrenchEstimatorParams")
      .def(nb::init<>())
      .def_rw("torque_cutoff", &fg::WrenchEstimatorParams::torque_cutoff)
      .def_rw("torque_ripple_db", &fg::WrenchEstimatorParams::torque_ripple_db)
      .def_rw("accel_filter", &fg::WrenchEstimatorParams::accel_filter)
      .def_rw("accel_cutoff", &fg::WrenchEstimatorParams::accel_cutoff)
      .def_rw("accel_ripple_db", &fg::WrenchEstimatorParams::accel_ripple_db)
      .def_rw("c_acc", &fg::WrenchEstimatorParams::c_acc)
      .def_rw("j_acc", &fg::WrenchEstimatorParams::j_acc)
      .def_rw("steer_inertia", &fg::WrenchEstimatorParams::steer_inertia)
      .def_rw("max_steer_accel", &fg::WrenchEstimatorParams::max_steer_accel)
      .def_rw("slew_mass", &fg::WrenchEstimatorParams::slew_mass)
      .def_rw("slew_relaxation", &fg::WrenchEstimatorParams::slew_relaxation)
      .def_rw("t_dz", &fg::WrenchEstimatorParams::t_dz)
      .def_rw("t_dz_blend", &fg::WrenchEstimatorParams::t_dz_blend)
      .def_rw("drive_time_constant", &fg::WrenchEstimatorParams::drive_time_constant)
      .def_rw("speed_correction_hz", &fg::WrenchEstimatorParams::speed_correction_hz)
      .def_rw("model_tolerance", &fg::WrenchEstimatorParams::model_tolerance)
      .def_rw("model_settle_time", &fg::WrenchEstimatorParams::model_settle_time)
      .def_rw("rho", &fg::WrenchEstimatorParams::rho)
      .def_rw("load_fight", &fg::WrenchEstimatorParams::load_fight)
      .def_rw("push_height", &fg::WrenchEstimatorParams::push_height)
      .def_rw("inertia_height", &fg::WrenchEstimatorParams::inertia_height)
      .def_rw("creep_damping", &fg::WrenchEstimatorParams::creep_damping)
      .def_rw("steer_stiffness", &fg::WrenchEstimatorParams::steer_stiffness)
      .def_rw("force_noise", &fg::WrenchEstimatorParams::force_noise)
      .def_rw("prior_force", &fg::WrenchEstimatorParams::prior_force)
      .def_rw("prior_torque", &fg::WrenchEstimatorParams::prior_torque)
      .def_rw("min_resolution", &fg::WrenchEstimatorParams::min_resolution)

      .def("validate", &fg::WrenchEstimatorParams::validate);
  nb::class_<fg::ModeSelectorParams>(m, "ModeSelectorParams")
      .def(nb::init<>())
      .def_rw("c_tf", &fg::ModeSelectorParams::c_tf)
      .def_rw("c_tt", &fg::ModeSelectorParams::c_tt)
      .def_rw("c_in", &fg::ModeSelectorParams::c_in)
      .def_rw("c_dwell", &fg::ModeSelectorParams::c_dwell)
      .def("validate", &fg::ModeSelectorParams::validate);
  nb::class_<fg::MotionAssistanceParams>(m, "MotionAssistanceParams")
      .def(nb::init<>())
      .def_rw("m_ttf", &fg::MotionAssistanceParams::m_ttf)
      .def_rw("d_ttf", &fg::MotionAssistanceParams::d_ttf)
      .def_rw("j_rtf", &fg::MotionAssistanceParams::j_rtf)
      .def_rw("d_rtf", &fg::MotionAssistanceParams::d_rtf)
      .def_rw("v_max", &fg::MotionAssistanceParams::v_max)
      .def_rw("w_max", &fg::MotionAssistanceParams::w_max)
      .def("validate", &fg::MotionAssistanceParams::validate);
  nb::class_<fg::PushIntentParams>(m, "PushIntentParams")
      .def(nb::init<>())
      .def_rw("c_rho_g", &fg::PushIntentParams::c_rho_g)
      .def_rw("c_gamma_g", &fg::PushIntentParams::c_gamma_g)
      .def_rw("t_deadband", &fg::PushIntentParams::t_deadband)
      .def_rw("rho_max", &fg::PushIntentParams::rho_max)
      .def_rw("gamma_max", &fg::PushIntentParams::gamma_max)
      .def_rw("path_spacing", &fg::PushIntentParams::path_spacing)
      .def_rw("world_anchored", &fg::PushIntentParams::world_anchored)
      .def_rw("turn_torque", &fg::PushIntentParams::turn_torque)
      .def_rw("deliberate_time", &fg::PushIntentParams::deliberate_time)
      .def_rw("turn_time_constant", &fg::PushIntentParams::turn_time_constant)
      .def_rw("reanchor_after", &fg::PushIntentParams::reanchor_after)
      .def_rw("min_push_rho", &fg::PushIntentParams::min_push_rho)
      .def_rw("reach_time_constant", &fg::PushIntentParams::reach_time_constant)
      .def("validate", &fg::PushIntentParams::validate);
  nb::class_<fg::KinematicsParams>(m, "KinematicsParams")
      .def(nb::init<>())
      .def_rw("icr_length_scale", &fg::KinematicsParams::icr_length_scale)
      .def_rw("min_contact_speed", &fg::KinematicsParams::min_contact_speed)
      .def("validate", &fg::KinematicsParams::validate);
  nb::class_<fg::MotionControlParams>(m, "MotionControlParams")
      .def(nb::init<>())
      .def_rw("icr_rate", &fg::MotionControlParams::icr_rate)
      .def_rw("icr_accel", &fg::MotionControlParams::icr_accel)
      .def_rw("icr_brake", &fg::MotionControlParams::icr_brake)
      .def_rw("steer_rate", &fg::MotionControlParams::steer_rate)
      .def_rw("steer_accel", &fg::MotionControlParams::steer_accel)
      .def_rw("decel", &fg::MotionControlParams::decel)
      .def_rw("speed_time_constant", &fg::MotionControlParams::speed_time_constant)
      .def_rw("aligned", &fg::MotionControlParams::aligned)
      .def_rw("start_slew", &fg::MotionControlParams::start_slew)
      .def("validate", &fg::MotionControlParams::validate);
  nb::class_<fg::InputMonitorParams>(m, "InputMonitorParams")
      .def(nb::init<>())
      .def_rw("torque_max", &fg::InputMonitorParams::torque_max)
      .def_rw("torque_rate_max", &fg::InputMonitorParams::torque_rate_max)
      .def_rw("torque_noise", &fg::InputMonitorParams::torque_noise)
      .def_rw("steer_rate_max", &fg::InputMonitorParams::steer_rate_max)
      .def_rw("angle_noise", &fg::InputMonitorParams::angle_noise)
      .def_rw("wheel_speed_max", &fg::InputMonitorParams::wheel_speed_max)
      .def_rw("wheel_accel_max", &fg::InputMonitorParams::wheel_accel_max)
      .def_rw("speed_noise", &fg::InputMonitorParams::speed_noise)
      .def_rw("odometry_residual_max", &fg::InputMonitorParams::odometry_residual_max)
      .def_rw("steer_track_max", &fg::InputMonitorParams::steer_track_max)
      .def_rw("latch_time", &fg::InputMonitorParams::latch_time)
      .def_rw("recovery_time", &fg::InputMonitorParams::recovery_time)
      .def_rw("torque_stuck_time", &fg::InputMonitorParams::torque_stuck_time)
      .def_rw("statics_residual_max", &fg::InputMonitorParams::statics_residual_max)
      .def_rw("statics_residual_time", &fg::InputMonitorParams::statics_residual_time)
      .def_rw("statics_residual_jolt_max", &fg::InputMonitorParams::statics_residual_jolt_max)
      .def_rw("statics_ring_time", &fg::InputMonitorParams::statics_ring_time)
      .def("validate", &fg::InputMonitorParams::validate);
  nb::class_<fg::SupervisorParams>(m, "SupervisorParams")
      .def(nb::init<>())
      .def_rw("mode1_min_turn_radius", &fg::SupervisorParams::mode1_min_turn_radius)
      .def_rw("mode2_min_turn_radius", &fg::SupervisorParams::mode2_min_turn_radius)
      .def_rw("zero_speed", &fg::SupervisorParams::zero_speed)
      .def_rw("mode2_margin", &fg::SupervisorParams::mode2_margin)
      .def("validate", &fg::SupervisorParams::validate);
  nb::class_<fg::OccupancyMapParams>(m, "OccupancyMapParams")
      .def(nb::init<>())
      .def_rw("resolution", &fg::OccupancyMapParams::resolution)
      .def_rw("size", &fg::OccupancyMapParams::size)
      .def_rw("median_window", &fg::OccupancyMapParams::median_window)
      .def_rw("max_range", &fg::OccupancyMapParams::max_range)
      .def_rw("min_range", &fg::OccupancyMapParams::min_range)
      .def_rw("memory_time", &fg::OccupancyMapParams::memory_time)
      .def_rw("free_memory_time", &fg::OccupancyMapParams::free_memory_time)
      .def_rw("shadow_memory_time", &fg::OccupancyMapParams::shadow_memory_time)
      .def_rw("inf_is_no_return", &fg::OccupancyMapParams::inf_is_no_return)
      .def_rw("suspect_time", &fg::OccupancyMapParams::suspect_time)
      .def_rw("suspect_cells", &fg::OccupancyMapParams::suspect_cells)
      .def_rw("initial_free_radius", &fg::OccupancyMapParams::initial_free_radius)
      .def_prop_rw("laser_x", [](const fg::OccupancyMapParams& p) { return p.laser_position.x; },
                   [](fg::OccupancyMapParams& p, double v) { p.laser_position.x = v; })
      .def_prop_rw("laser_y", [](const fg::OccupancyMapParams& p) { return p.laser_position.y; },
                   [](fg::OccupancyMapParams& p, double v) { p.laser_position.y = v; })
      .def_rw("laser_yaw", &fg::OccupancyMapParams::laser_yaw)
      .def_rw("footprint_half_x", &fg::OccupancyMapParams::footprint_half_x)
      .def_rw("footprint_half_y", &fg::OccupancyMapParams::footprint_half_y)
      .def_rw("max_beams", &fg::OccupancyMapParams::max_beams)
      .def_rw("clearance_cap", &fg::OccupancyMapParams::clearance_cap)
      .def("validate", &fg::OccupancyMapParams::validate);
  nb::class_<fg::LocalPlannerParams>(m, "LocalPlannerParams")
      .def(nb::init<>())
      .def_rw("curvature_samples", &fg::LocalPlannerParams::curvature_samples)
      .def_rw("return_samples", &fg::LocalPlannerParams::return_samples)
      .def_rw("switch_distance", &fg::LocalPlannerParams::switch_distance)
      .def_rw("reach", &fg::LocalPlannerParams::reach)
      .def_rw("step", &fg::LocalPlannerParams::step)
      .def_rw("horizon", &fg::LocalPlannerParams::horizon)
      .def_rw("sim_dt", &fg::LocalPlannerParams::sim_dt)
      .def_rw("accel", &fg::LocalPlannerParams::accel)
      .def_rw("window_time", &fg::LocalPlannerParams::window_time)
      .def_rw("min_turn_radius", &fg::LocalPlannerParams::min_turn_radius)
      .def_rw("curvature_rate", &fg::LocalPlannerParams::curvature_rate)
      .def_rw("chassis_half_x", &fg::LocalPlannerParams::chassis_half_x)
      .def_rw("chassis_half_y", &fg::LocalPlannerParams::chassis_half_y)
      .def_rw("wheel_width", &fg::LocalPlannerParams::wheel_width)
      .def_rw("traversable", &fg::LocalPlannerParams::traversable)
      .def_rw("squeeze", &fg::LocalPlannerParams::squeeze)
      .def_rw("squeeze_cost", &fg::LocalPlannerParams::squeeze_cost)
      .def_rw("unknown_cost", &fg::LocalPlannerParams::unknown_cost)
      .def_rw("blocked_cost", &fg::LocalPlannerParams::blocked_cost)
      .def_rw("max_detour", &fg::LocalPlannerParams::max_detour)
      .def_rw("stop_distance", &fg::LocalPlannerParams::stop_distance)
      .def_rw("c_steer", &fg::LocalPlannerParams::c_steer)
      .def_rw("c_clearance", &fg::LocalPlannerParams::c_clearance)
      .def_rw("comfort", &fg::LocalPlannerParams::comfort)
      .def_rw("min_speed", &fg::LocalPlannerParams::min_speed)
      .def_rw("time_to_collision", &fg::LocalPlannerParams::time_to_collision)
      .def_rw("safety_margin", &fg::LocalPlannerParams::safety_margin)
      .def_rw("c_d_goal", &fg::LocalPlannerParams::c_d_goal)
      .def_rw("c_d_path", &fg::LocalPlannerParams::c_d_path)
      .def_rw("c_speed", &fg::LocalPlannerParams::c_speed)
      .def("validate", &fg::LocalPlannerParams::validate);
  nb::class_<fg::SharedControlParams>(m, "SharedControlParams")
      .def(nb::init<>())
      .def_rw("enabled", &fg::SharedControlParams::enabled)
      .def_rw("scan_timeout", &fg::SharedControlParams::scan_timeout)
      .def_rw("planner_period", &fg::SharedControlParams::planner_period)
      .def_rw("unseen_speed", &fg::SharedControlParams::unseen_speed)
      .def_rw("unseen_yaw_rate", &fg::SharedControlParams::unseen_yaw_rate)
      .def_rw("min_speed", &fg::SharedControlParams::min_speed)
      .def("validate", &fg::SharedControlParams::validate);
  nb::class_<fg::ControllerOptions>(m, "ControllerOptions")
      .def(nb::init<>())
      .def_rw("standstill_speed", &fg::ControllerOptions::standstill_speed)
      .def_rw("standstill_yaw_rate", &fg::ControllerOptions::standstill_yaw_rate)
      .def_rw("steer_tolerance", &fg::ControllerOptions::steer_tolerance)
      .def_rw("consistency_residual", &fg::ControllerOptions::consistency_residual)
      .def_rw("consistency_angle", &fg::ControllerOptions::consistency_angle)
      .def_rw("hold_time", &fg::ControllerOptions::hold_time)
      .def_rw("max_dt", &fg::ControllerOptions::max_dt)
      .def_rw("consistency_icr_rate", &fg::ControllerOptions::consistency_icr_rate)
      .def_rw("consistency_jerk", &fg::ControllerOptions::consistency_jerk)
      .def_rw("settle_time", &fg::ControllerOptions::settle_time)
      .def("validate", &fg::ControllerOptions::validate);
  nb::class_<fg::ControllerParams>(m, "ControllerParams", "All parameters of the Controller; defaults = thesis table 4.2.")
      .def(nb::init<>())
      .def_rw("geometry", &fg::ControllerParams::geometry)
      .def_rw("estimator", &fg::ControllerParams::estimator)
      .def_rw("mode_selector", &fg::ControllerParams::mode_selector)
      .def_rw("motion_assistance", &fg::ControllerParams::motion_assistance)
      .def_rw("push_intent", &fg::ControllerParams::push_intent)
      .def_rw("kinematics", &fg::ControllerParams::kinematics)
      .def_rw("motion_control", &fg::ControllerParams::motion_control)
      .def_rw("monitor", &fg::ControllerParams::monitor)
      .def_rw("supervisor", &fg::ControllerParams::supervisor)
      .def_rw("occupancy_map", &fg::ControllerParams::occupancy_map)
      .def_rw("local_planner", &fg::ControllerParams::local_planner)
      .def_rw("shared_control", &fg::ControllerParams::shared_control)
      .def_rw("options", &fg::ControllerParams::options)
      .def("validate", &fg::ControllerParams::validate);
}

void bind_filters(nb::module_& m) {
  nb::class_<fg::BiquadCoefficients>(m, "BiquadCoefficients",
                                     "H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).")
      .def(nb::init<>())
      .def_rw("b0", &fg::BiquadCoefficients::b0)
      .def_rw("b1", &fg::BiquadCoefficients::b1)
      .def_rw("b2", &fg::BiquadCoefficients::b2)
      .def_rw("a1", &fg::BiquadCoefficients::a1)
      .def_rw("a2", &fg::BiquadCoefficients::a2)
      .def_prop_ro("b", [](const fg::BiquadCoefficients& c) { return nb::make_tuple(c.b0, c.b1, c.b2); })
      .def_prop_ro("a", [](const fg::BiquadCoefficients& c) { return nb::make_tuple(1.0, c.a1, c.a2); })
      .def("dc_gain", &fg::BiquadCoefficients::dc_gain);
  m.def("design_cheby1_lowpass", &fg::design_cheby1_lowpass, "cutoff"_a, "ripple_db"_a, "normalise_dc"_a = true,
        "2nd-order Chebyshev I low-pass (eq. 4.2), cutoff normalised to Nyquist, as scipy.signal.cheby1.");
  m.def("design_butter_lowpass", &fg::design_butter_lowpass, "cutoff"_a,
        "2nd-order Butterworth low-pass, cutoff normalised to Nyquist, as scipy.signal.butter.");
  nb::class_<fg::Biquad>(m, "Biquad", "One biquad channel in transposed direct form II (as scipy.signal.lfilter).")
      .def(nb::init<const fg::BiquadCoefficients&>(), "coefficients"_a)
      .def("step", &fg::Biquad::step, "x"_a)
      .def("reset", &fg::Biquad::reset)
      .def("reset_to", &fg::Biquad::reset_to, "x"_a)
      .def_prop_ro("coefficients", &fg::Biquad::coefficients)
      .def("filter",
           [](fg::Biquad& b, const InputVector& x) {
             const size_t n = x.shape(0);
             Vector y = new_array<Vector>({n});
             for (size_t k = 0; k < n; ++k) y.data()[k] = b.step(x.data()[k * x.stride(0)]);
             return y;
           },
           "x"_a, "Filters a 1-D array sample by sample, continuing from the current state.");
}

void bind_components(nb::module_& m) {
  nb::class_<fg::WrenchEstimate>(m, "WrenchEstimate")
      .def(nb::init<>())
      .def_rw("wrench", &fg::WrenchEstimate::wrench)
      .def_ro("std", &fg::WrenchEstimate::std, "Posterior standard deviation of fx, fy, tz [N, N, N m].")
      .def_ro("resolution", &fg::WrenchEstimate::resolution,
              "1 - posterior/prior variance of fx, fy, tz: 1 resolved by the wheels, 0 not seen.")
      .def_ro("observable", &fg::WrenchEstimate::observable, "AXIS_FX | AXIS_FY | AXIS_TZ bits reported.")
      .def_ro("residual", &fg::WrenchEstimate::residual, "rms of the rolling forces no wrench explains [N].")
      .def_prop_ro("misfit", [](nb::handle s) { return wheel_view(nb::cast<fg::WrenchEstimate&>(s).misfit, s); },
                   "Per wheel: the rolling force no wrench explains [N].")
      .def_prop_ro("torque_filtered", [](nb::handle s) { return wheel_view(nb::cast<fg::WrenchEstimate&>(s).torque_filtered, s); })
      .def_ro("slew_wrench", &fg::WrenchEstimate::slew_wrench,
              "The moving ICR's tyre fight as a wrench, rho k L^T (v beta_dot), filtered [N, N, N m].")
      .def_ro("creep_wrench", &fg::WrenchEstimate::creep_wrench,
              "The compliance steer's tyre fight as a wrench, L^T (b s tau / K) [N, N, N m].")
      .def_ro("accel", &fg::WrenchEstimate::accel,
              "Filtered acceleration of the chassis at P, robot frame, centripetal terms included.")
      .def_prop_ro("inertial_force", [](nb::handle s) { return wheel_view(nb::cast<fg::WrenchEstimate&>(s).inertial_force, s); })
      .def_prop_ro("steer_inertial", [](nb::handle s) { return wheel_view(nb::cast<fg::WrenchEstimate&>(s).steer_inertial, s); })
      .def_prop_ro("torque_net", [](nb::handle s) { return wheel_view(nb::cast<fg::WrenchEstimate&>(s).torque_net, s); })
      .def_prop_ro("rolling_force", [](nb::handle s) { return wheel_view(nb::cast<fg::WrenchEstimate&>(s).rolling_force, s); });
  m.def("wrench_from_steer_torques",
        [](const fg::Geometry& g, nb::handle torque, nb::handle angle) {
          return fg::wrench_from_steer_torques(g, to_wheel_array(torque, "steer_torque", true),
                                               to_wheel_array(angle, "steer_angle", true));
        },
        "geometry"_a, "steer_torque"_a, "steer_angle"_a,
        "The statics of eqs. 4.5-4.17: the wrench [N, N, N m] balanced by the steering torques [N m].");

  m.attr("AXIS_FX") = static_cast<std::uint32_t>(fg::kAxisFx);
  m.attr("AXIS_FY") = static_cast<std::uint32_t>(fg::kAxisFy);
  m.attr("AXIS_TZ") = static_cast<std::uint32_t>(fg::kAxisTz);
  m.def("statics_matrix",
        [](const fg::Geometry& g, nb::handle angle, double rho) {
          if (!(std::isfinite(rho) && rho >= 0.0)) throw nb::value_error("rho must be finite and >= 0");
          const fg::Statics st = fg::statics_matrix(g, to_wheel_array(angle, "steer_angle", true), rho);
          Matrix out = new_array<Matrix>({fg::kNumWheels, 3});
          for (size_t i = 0; i < fg::kNumWheels; ++i)
            for (size_t c = 0; c < 3; ++c) out.data()[3 * i + c] = st.g[i][c];
          return out;
        },
        "geometry"_a, "steer_angle"_a, "rho"_a,
        "G (4 x 3): the rolling forces [N] of the wheels at steer_angle for a unit fx, fy, tz at P, "
        "with lateral/rolling contact stiffness ratio rho (docs/physics.md).");
  m.def("push_statics_matrix",
        [](const fg::Geometry& g, nb::handle angle, nb::handle speed, double rho, double load_fight,
           double height) {
          if (!(std::isfinite(rho) && rho >= 0.0)) throw nb::value_error("rho must be finite and >= 0");
          if (!(std::isfinite(load_fight) && load_fight >= 0.0))
            throw nb::value_error("load_fight must be finite and >= 0");
          if (!(std::isfinite(height) && height > 0.0)) throw nb::value_error("height must be finite and > 0");
          const fg::Statics st = fg::push_statics_matrix(g, to_wheel_array(angle, "steer_angle", true),
                                                         to_wheel_array(speed, "rolling_speed", true), rho,
                                                         load_fight, height);
          Matrix out = new_array<Matrix>({fg::kNumWheels, 3});
          for (size_t i = 0; i < fg::kNumWheels; ++i)
            for (size_t c = 0; c < 3; ++c) out.data()[3 * i + c] = st.g[i][c];
          return out;
        },
        "geometry"_a, "steer_angle"_a, "rolling_speed"_a, "rho"_a, "load_fight"_a, "height"_a,
        "G' (4 x 3) of a push at `height` above the floor on wheels rolling at rolling_speed [m/s]: G "
        "and the drives' fight under the push's load transfer (docs/physics.md).");
  nb::class_<fg::WrenchEstimator>(m, "WrenchEstimator", "Applied force and torque from the steering torques (section 4.5.1).")
      .def(nb::init<const fg::Geometry&, const fg::WrenchEstimatorParams&>(), "geometry"_a, "params"_a)
      .def("step",
           [](fg::WrenchEstimator& e, nb::handle torque, nb::handle angle, nb::handle speed, double dt) {
             const fg::Frame f = checked_frame(torque, angle, speed);
             return e.step(f, checked_dt(dt));
           },
           "steer_torque"_a, "steer_angle"_a, "wheel_speed"_a, "dt"_a,
           "One sample: torques [N m], angles [rad], wheel speeds [rad/s], dt [s] -> WrenchEstimate (a copy).")
      .def("step_with_command",
           [](fg::WrenchEstimator& e, nb::handle torque, nb::handle angle, nb::handle speed,
              const fg::WheelCommand& executing, const fg::Twist& twist, const fg::Twist& odometry,
              double dt) {
             const fg::Frame f = checked_frame(torque, angle, speed);
             return e.step(f, executing, checked_twist(twist), checked_twist(odometry), checked_dt(dt));
           },
           "steer_torque"_a, "steer_angle"_a, "wheel_speed"_a, "executing"_a, "twist"_a,
           "odometry"_a, "dt"_a,
           "One sample with the set points the platform executes, the twist they realise and "
           "the measured twist (the models of eq. 4.3).")
      .def("reset", &fg::WrenchEstimator::reset)
      .def_prop_ro("params", &fg::WrenchEstimator::params)
      .def_prop_ro("geometry", &fg::WrenchEstimator::geometry);

  nb::class_<fg::ModeSelector>(m, "ModeSelector", "Mode FSM (section 4.5.2, fig. 4.7).")
      .def(nb::init<const fg::ModeSelectorParams&>(), "params"_a)
      .def("step",
           [](fg::ModeSelector& s, const fg::Wrench& w, bool standstill, double dt) {
             return s.step(checked_wrench(w), standstill, checked_dt(dt));
           },
           "wrench"_a, "standstill"_a, "dt"_a)
      .def("reset", &fg::ModeSelector::reset)
      .def_prop_ro("mode", &fg::ModeSelector::mode)
      .def_prop_ro("inactive_time", &fg::ModeSelector::inactive_time)
      .def_prop_ro("params", &fg::ModeSelector::params);

  nb::class_<fg::MotionAssistance>(m, "MotionAssistance", "Virtual mass-damper (section 4.5.3, eqs. 4.18-4.19).")
      .def(nb::init<const fg::MotionAssistanceParams&>(), "params"_a)
      .def("step",
           [](fg::MotionAssistance& a, fg::Mode mode, const fg::Wrench& w, double dt) {
             return a.step(mode, checked_wrench(w), checked_dt(dt));
           },
           "mode"_a, "wrench"_a, "dt"_a)
      .def("reset", &fg::MotionAssistance::reset)
      .def_prop_ro("speed", &fg::MotionAssistance::speed)
      .def_prop_ro("yaw_rate", &fg::MotionAssistance::yaw_rate)
      .def_prop_ro("saturated", &fg::MotionAssistance::saturated)
      .def_prop_ro("params", &fg::MotionAssistance::params);
  m.def("first_order_step", &fg::first_order_step, "x"_a, "u"_a, "m"_a, "d"_a, "dt"_a);

  nb::class_<fg::PushGoal>(m, "PushGoal", "Goal (rho [m], gamma [rad]) and the arc of path points to it.")
      .def(nb::init<>())
      .def_ro("rho", &fg::PushGoal::rho)
      .def_ro("gamma", &fg::PushGoal::gamma)
      .def_ro("point", &fg::PushGoal::point)
      .def_ro("curvature", &fg::PushGoal::curvature)
      .def_ro("arc_length", &fg::PushGoal::arc_length)
      .def_ro("path_size", &fg::PushGoal::path_size)
      .def_ro("active", &fg::PushGoal::active, "The intent is anchored in the odometry frame.")
      .def_prop_ro("goal_x", [](const fg::PushGoal& g) { return g.goal_world.x; }, "The goal, odometry frame [m].")
      .def_prop_ro("goal_y", [](const fg::PushGoal& g) { return g.goal_world.y; })
      .def_prop_ro("anchor_x", [](const fg::PushGoal& g) { return g.anchor_world.x; },
                   "The robot's projection on the intent line, odometry frame [m].")
      .def_prop_ro("anchor_y", [](const fg::PushGoal& g) { return g.anchor_world.y; })
      .def_ro("heading", &fg::PushGoal::heading, "The intent line's heading, odometry frame [rad].")
      .def_prop_ro("path", [](const fg::PushGoal& g) {
        Matrix path = new_array<Matrix>({g.path_size, 2});
        for (size_t j = 0; j < g.path_size; ++j) {
          path.data()[2 * j] = g.path[j].x;
          path.data()[2 * j + 1] = g.path[j].y;
        }
        return path;
      }, nb::rv_policy::move, "(n, 2) array of path points [m] (a copy).");
  nb::class_<fg::PushIntent>(m, "PushIntent", "Push intent (section 4.5.4, eqs. 4.20-4.21).")
      .def(nb::init<const fg::PushIntentParams&>(), "params"_a)
      .def("compute",
           [](const fg::PushIntent& p, const fg::Wrench& w) {
             fg::PushGoal goal;
             p.compute(checked_wrench(w), goal);
             return goal;
           },
           "wrench"_a)
      .def("step",
           [](fg::PushIntent& p, const fg::Wrench& w, std::uint32_t observable, const fg::Pose& pose,
              bool forward, double dt) {
             fg::PushGoal goal;
             p.step(checked_wrench(w), observable, pose, forward, checked_dt(dt), goal);
             return goal;
           },
           "wrench"_a, "observable"_a, "pose"_a, "forward"_a, "dt"_a,
           "One tick of the world-anchored intent (docs/physics.md) -> PushGoal.")
      .def("reset", &fg::PushIntent::reset)
      .def_prop_ro("active", &fg::PushIntent::active)
      .def_prop_ro("params", &fg::PushIntent::params);
  m.def("arc_point", [](double k, double s) { return fg::arc_point(k, s); }, "curvature"_a, "s"_a);

  m.def("icr_from_twist", &fg::icr_from_twist, "twist"_a, "length_scale"_a);
  m.def("twist_from_icr", &fg::twist_from_icr, "icr"_a, "length_scale"_a);
  m.def("angle_difference", &fg::angle_difference, "a"_a, "b"_a);
  nb::class_<fg::Kinematics>(m, "Kinematics", "Twist <-> ICR <-> wheel set points, and odometry.")
      .def(nb::init<const fg::Geometry&, const fg::KinematicsParams&>(), "geometry"_a, "params"_a)
      .def("to_wheels",
           [](const fg::Kinematics& k, const fg::Twist& t, nb::handle current) {
             const fg::WheelArray steer =
                 current.is_none() ? fg::WheelArray{} : to_wheel_array(current, "current_steer", true);
             return k.to_wheels(checked_twist(t), steer);
           },
           "twist"_a, "current_steer"_a = nb::none())
      .def("to_twist",
           [](const fg::Kinematics& k, nb::handle angle, nb::handle speed) {
             return k.to_twist(to_wheel_array(angle, "steer_angle", true),
                               to_wheel_array(speed, "wheel_speed", true));
           },
           "steer_angle"_a, "wheel_speed"_a)
      .def_prop_ro("geometry", &fg::Kinematics::geometry)
      .def_prop_ro("params", &fg::Kinematics::params);

  nb::class_<fg::Supervisor>(m, "Supervisor", "Mode constraints on the ICR and default wheel orientation (annex B).")
      .def(nb::init<const fg::Geometry&, const fg::SupervisorParams&>(), "geometry"_a, "params"_a)
      .def("constrain", [](const fg::Supervisor& s, fg::Mode mode, const fg::Twist& t) {
             return s.constrain(mode, checked_twist(t));
           }, "mode"_a, "twist"_a)
      .def("is_zero", &fg::Supervisor::is_zero, "twist"_a)
      .def("default_steer", [](const fg::Supervisor& s, fg::Mode mode) {
             Vector out = new_array<Vector>({fg::kNumWheels});
             const fg::WheelArray& steer = s.default_steer(mode);
             for (size_t i = 0; i < fg::kNumWheels; ++i) out.data()[i] = steer[i];
             return out;
           }, "mode"_a)
      .def_prop_ro("params", &fg::Supervisor::params);
}

/// A ScanView over a 1-D float64 array, checked for shape; the array must outlive the call.
fg::ScanView scan_view(const InputVector& ranges, std::vector<double>& buffer, double angle_min,
                       double angle_max, double angle_increment) {
  fg::ScanView scan;
  scan.count = ranges.shape(0);
  if (ranges.stride(0) == 1) {
    scan.ranges = ranges.data();
  } else {  // a strided view: copy (outside any control loop's hot path)
    buffer.resize(scan.count);
    for (size_t i = 0; i < scan.count; ++i) buffer[i] = ranges.data()[i * ranges.stride(0)];
    scan.ranges = buffer.data();
  }
  scan.angle_min = angle_min;
  scan.angle_max = angle_max;
  scan.angle_increment = angle_increment;
  return scan;
}

void bind_shared_control(nb::module_& m) {
  nb::enum_<fg::CellState>(m, "CellState", nb::is_arithmetic())
      .value("UNKNOWN", fg::CellState::kUnknown)
      .value("FREE", fg::CellState::kFree)
      .value("OCCUPIED", fg::CellState::kOccupied);
  nb::class_<fg::ScanStats>(m, "ScanStats", "Beams of the last scan: valid, invalid (ignored), returns.")
      .def_ro("beams", &fg::ScanStats::beams)
      .def_ro("valid", &fg::ScanStats::valid)
      .def_ro("invalid", &fg::ScanStats::invalid)
      .def_ro("returns", &fg::ScanStats::returns)
      .def_ro("accepted", &fg::ScanStats::accepted)
      .def_ro("contradicted", &fg::ScanStats::contradicted)
      .def_ro("contradicts_memory", &fg::ScanStats::contradicts_memory)
      .def_prop_ro("suspect", &fg::ScanStats::suspect)
      .def_prop_ro("rejected_because", [](const fg::ScanStats& s) { return std::string(s.rejected_because); });
  nb::class_<fg::OccupancyMap>(m, "OccupancyMap", "Robot-centred local grid from the laser (section 4.5.5).")
      .def(nb::init<const fg::OccupancyMapParams&>(), "params"_a)
      .def("update",
           [](fg::OccupancyMap& map, const InputVector& ranges, double angle_min, double angle_max,
              double angle_increment, double time) {
             std::vector<double> buffer;
             return map.update(scan_view(ranges, buffer, angle_min, angle_max, angle_increment), time);
           },
           "ranges"_a, "angle_min"_a, "angle_max"_a, "angle_increment"_a, "time"_a,
           nb::rv_policy::reference_internal)
      .def("move", &fg::OccupancyMap::move, "twist"_a, "dt"_a)
      .def("reset", &fg::OccupancyMap::reset)
      .def("clearance", &fg::OccupancyMap::clearance, "x"_a, "y"_a)
      .def_prop_ro("cells_per_side", &fg::OccupancyMap::cells_per_side)
      .def_prop_ro("origin", &fg::OccupancyMap::origin)
      .def_prop_ro("grid", [](const fg::OccupancyMap& map) {
        const size_t n = static_cast<size_t>(map.cells_per_side());
        auto* data = new std::uint8_t[n * n];
        for (size_t k = 0; k < n * n; ++k) data[k] = static_cast<std::uint8_t>(map.cells()[k]);
        nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<std::uint8_t*>(p); });
        return nb::ndarray<nb::numpy, std::uint8_t, nb::ndim<2>>(data, {n, n}, owner);
      }, nb::rv_policy::move, "(n, n) uint8 array indexed [iy, ix]: 0 unknown, 1 free, 2 occupied (a copy).")
      .def_prop_ro("last_stats", &fg::OccupancyMap::last_stats)
      .def_prop_ro("scan_frame", [](const fg::OccupancyMap& map) {
        const auto t = map.to_scan();
        return nb::make_tuple(t[0], t[1], t[2], t[3]);
      }, "(cos, sin, x, y): from the robot frame now to the robot frame of the last scan.")
      .def_prop_ro("distance_field", [](const fg::OccupancyMap& map) { return grid_copy(map, map.distance_cells()); },
                   nb::rv_policy::move, "(n, n) distances [cells] from each cell centre to the nearest unknown cell's centre (a copy).")
      .def_prop_ro("obstacle_distances", [](const fg::OccupancyMap& map) { return grid_copy(map, map.obstacle_distances()); },
                   nb::rv_policy::move, "(n, n) distances [m] from each cell centre to the nearest obstacle box (a copy).")
      .def_prop_ro("obstacle_boxes", [](const fg::OccupancyMap& map) {
        const size_t cells = map.cells().size();
        size_t count = 0;
        fg::Box box;
        for (size_t k = 0; k < cells; ++k) count += map.obstacle_box(k, box) ? 1 : 0;
        Matrix out = new_array<Matrix>({count, size_t{5}});
        size_t row = 0;
        for (size_t k = 0; k < cells; ++k)
          if (map.obstacle_box(k, box)) {
            double* r = out.data() + 5 * row++;
            r[0] = static_cast<double>(k);
            r[1] = box.x0; r[2] = box.y0; r[3] = box.x1; r[4] = box.y1;
          }
        return out;
      }, nb::rv_policy::move, "(m, 5): cell index and box (x0, y0, x1, y1) [m, scan frame] of each cell's returns (a copy).")
      .def_prop_ro("params", &fg::OccupancyMap::params);

  nb::class_<fg::Plan>(m, "Plan")
      .def_ro("twist", &fg::Plan::twist)
      .def_ro("found", &fg::Plan::found)
      .def_ro("evaluated", &fg::Plan::evaluated)
      .def_ro("admissible", &fg::Plan::admissible)
      .def_ro("cost", &fg::Plan::cost)
      .def_ro("free_distance", &fg::Plan::free_distance)
      .def_ro("curvature", &fg::Plan::curvature)
      .def_ro("return_curvature", &fg::Plan::return_curvature)
      .def_ro("limited", &fg::Plan::limited);
  nb::class_<fg::Footprint>(m, "Footprint", "The robot's footprint as circles (robot frame).")
      .def_prop_ro("circles", [](const fg::Footprint& f) {
        Matrix out = new_array<Matrix>({f.count, 3});
        for (size_t k = 0; k < f.count; ++k) {
          out.data()[3 * k] = f.centre[k].x;
          out.data()[3 * k + 1] = f.centre[k].y;
          out.data()[3 * k + 2] = f.radius[k];
        }
        return out;
      }, nb::rv_policy::move, "(n, 3) array: x, y, radius [m].")
      .def_ro("outer", &fg::Footprint::outer)
      .def_ro("inner", &fg::Footprint::inner);
  m.def("robot_footprint", &fg::robot_footprint, "geometry"_a, "params"_a);
  nb::class_<fg::LocalPlanner>(m, "LocalPlanner", "The DWA of eq. 4.22 over two-arc shapes, costs through free space.")
      .def(nb::init<const fg::Geometry&, const fg::OccupancyMapParams&, const fg::LocalPlannerParams&>(),
           "geometry"_a, "map"_a, "params"_a)
      .def("plan", &fg::LocalPlanner::plan, "map"_a, "current"_a, "user"_a, "goal"_a)
      .def("collides", &fg::LocalPlanner::collides, "map"_a, "x"_a, "y"_a, "yaw"_a)
      .def("time_free", &fg::LocalPlanner::time_free, "map"_a, "twist"_a)
      .def("free_distance", &fg::LocalPlanner::free_distance, "map"_a, "curvature"_a, "reach"_a)
      .def("goal_distance", &fg::LocalPlanner::goal_distance, "map"_a, "x"_a, "y"_a)
      .def("path_distance", &fg::LocalPlanner::path_distance, "map"_a, "x"_a, "y"_a)
      .def_prop_ro("footprint", &fg::LocalPlanner::footprint)
      .def_prop_ro("params", &fg::LocalPlanner::params);
  m.attr("SHARED_PLANNER") = static_cast<std::uint32_t>(fg::kSharedPlanner);
  m.attr("SHARED_LIMITED") = static_cast<std::uint32_t>(fg::kSharedLimited);
  m.attr("SHARED_BLOCKED") = static_cast<std::uint32_t>(fg::kSharedBlocked);
  m.attr("SHARED_STALE_SCAN") = static_cast<std::uint32_t>(fg::kSharedStaleScan);
}

void bind_controller(nb::module_& m) {
  m.attr("FAULT_STEER_TORQUE") = static_cast<std::uint32_t>(fg::kFaultSteerTorque);
  m.attr("FAULT_STEER_ANGLE") = static_cast<std::uint32_t>(fg::kFaultSteerAngle);
  m.attr("FAULT_WHEEL_SPEED") = static_cast<std::uint32_t>(fg::kFaultWheelSpeed);
  m.attr("FAULT_DT") = static_cast<std::uint32_t>(fg::kFaultDt);
  m.attr("FAULT_WRENCH") = static_cast<std::uint32_t>(fg::kFaultWrench);
  m.attr("FAULT_STEER_TORQUE_IMPLAUSIBLE") = static_cast<std::uint32_t>(fg::kFaultSteerTorqueImplausible);
  m.attr("FAULT_STEER_ANGLE_IMPLAUSIBLE") = static_cast<std::uint32_t>(fg::kFaultSteerAngleImplausible);
  m.attr("FAULT_WHEEL_SPEED_IMPLAUSIBLE") = static_cast<std::uint32_t>(fg::kFaultWheelSpeedImplausible);
  m.attr("FAULT_ODOMETRY") = static_cast<std::uint32_t>(fg::kFaultOdometry);
  m.attr("FAULT_STEER_TRACKING") = static_cast<std::uint32_t>(fg::kFaultSteerTracking);
  m.attr("FAULT_LATCHED") = static_cast<std::uint32_t>(fg::kFaultLatched);
  m.attr("FAULT_LASER") = static_cast<std::uint32_t>(fg::kFaultLaser);
  m.attr("FAULT_TWIST") = static_cast<std::uint32_t>(fg::kFaultTwist);
  m.attr("FAULT_STEER_TORQUE_STUCK") = static_cast<std::uint32_t>(fg::kFaultSteerTorqueStuck);
  m.attr("FAULT_STEER_TORQUE_RESIDUAL") = static_cast<std::uint32_t>(fg::kFaultSteerTorqueResidual);
  m.attr("STATUS_STANDSTILL") = static_cast<std::uint32_t>(fg::kStatusStandstill);
  m.attr("STATUS_ALIGNING") = static_cast<std::uint32_t>(fg::kStatusAligning);
  m.attr("STATUS_SATURATED") = static_cast<std::uint32_t>(fg::kStatusSaturated);
  m.attr("STATUS_STEERING") = static_cast<std::uint32_t>(fg::kStatusSteering);
  m.attr("STATUS_RECONFIGURING") = static_cast<std::uint32_t>(fg::kStatusReconfiguring);
  m.attr("STATUS_ICR_LIMITED") = static_cast<std::uint32_t>(fg::kStatusIcrLimited);

  nb::class_<fg::Command>(m, "Command",
                          "What one tick produces. Returned by reference: valid until the next step().")
      .def_ro("mode", &fg::Command::mode)
      .def_ro("twist", &fg::Command::twist)
      .def_ro("user_twist", &fg::Command::user_twist)
      .def_ro("icr", &fg::Command::icr)
      .def_ro("wheels", &fg::Command::wheels)
      .def_ro("estimate", &fg::Command::estimate)
      .def_ro("wrench", &fg::Command::wrench, "The wrench that drove the tick [N, N, N m].")
      .def_ro("wrench_observable", &fg::Command::wrench_observable, "AXIS_* bits of wrench that are known.")
      .def_ro("pose", &fg::Command::pose, "Odometry pose: the measured twist integrated since reset.")
      .def_ro("odometry", &fg::Command::odometry)
      .def_ro("goal", &fg::Command::goal)
      .def_ro("shared", &fg::Command::shared, "SHARED_* flags of SharedControl.")
      .def_ro("plan", &fg::Command::plan)
      .def_ro("scan_age", &fg::Command::scan_age)
      .def_ro("faults", &fg::Command::faults)
      .def_ro("fault_wheels", &fg::Command::fault_wheels, "bit i: wheel i's readings were at fault.")
      .def_ro("odometry_residual", &fg::Command::odometry_residual,
              "rms misfit of the wheel speeds to one ICR [m/s].")
      .def_ro("status", &fg::Command::status);

  nb::class_<fg::ControllerState>(m, "ControllerState",
                                  "A snapshot of a whole Controller (Controller.snapshot()): opaque, copyable "
                                  "(copy.copy, copy.deepcopy), restorable any number of times.")
      .def(nb::init<const fg::ControllerState&>(), "other"_a)
      .def("__copy__", [](const fg::ControllerState& s) { return fg::ControllerState(s); })
      .def("__deepcopy__", [](const fg::ControllerState& s, nb::handle) { return fg::ControllerState(s); }, "memo"_a)
      .def_prop_ro("clock", [](const fg::ControllerState& s) { return s.controller.clock; },
                   "The controller's clock when the snapshot was taken [s].")
      .def_prop_ro("params", [](const fg::ControllerState& s) { return s.params; },
                   "The parameters it was taken under (a copy).");

  nb::class_<fg::Controller>(m, "Controller", "The force-guidance pipeline: step(frame, dt) -> Command.")
      .def(nb::init<const fg::ControllerParams&>(), "params"_a = fg::ControllerParams{})
      .def("step", &fg::Controller::step, "frame"_a, "dt"_a, nb::rv_policy::reference_internal,
           "One tick [s]. Never raises on bad data: a non-finite value or dt <= 0 gives a zero twist "
           "and fault flags. The Command is the controller's own, overwritten by the next step.")
      .def("drive", &fg::Controller::drive, "frame"_a, "mode"_a, "twist"_a, "dt"_a,
           nb::rv_policy::reference_internal,
           "An open-loop tick for measurements: monitor and estimator as in step(), the platform "
           "driven along `twist` in `mode` whatever the push.")
      .def("step_with_wrench", &fg::Controller::step_with_wrench, "frame"_a, "wrench"_a, "dt"_a,
           nb::rv_policy::reference_internal,
           "A tick driven by a wrench measured elsewhere (a handle force sensor, a simulator's "
           "ground truth) instead of the estimate; Command.estimate still holds the estimate.")
      .def("step_arrays",
           [](fg::Controller& c, nb::handle torque, nb::handle angle, nb::handle speed, double dt) -> const fg::Command& {
             fg::Frame f;
             f.steer_torque = to_wheel_array(torque, "steer_torque", false);
             f.steer_angle = to_wheel_array(angle, "steer_angle", false);
             f.wheel_speed = to_wheel_array(speed, "wheel_speed", false);
             return c.step(f, dt);
           },
           "steer_torque"_a, "steer_angle"_a, "wheel_speed"_a, "dt"_a, nb::rv_policy::reference_internal)
      .def("run", &run_controller, "t"_a, "steer_torque"_a, "steer_angle"_a, "wheel_speed"_a,
           "dt0"_a = nb::none(), "Runs N samples (t (N,), others (N, 4)) -> dict of numpy arrays.")
      .def("update_scan",
           [](fg::Controller& c, const InputVector& ranges, double angle_min, double angle_max,
              double angle_increment) {
             std::vector<double> buffer;
             return c.update_scan(scan_view(ranges, buffer, angle_min, angle_max, angle_increment));
           },
           "ranges"_a, "angle_min"_a, "angle_max"_a, "angle_increment"_a, nb::rv_policy::reference_internal,
           "A laser scan taken now [m, rad] (as sensor_msgs/LaserScan): updates the occupancy map.")
      .def_prop_ro("occupancy_map", &fg::Controller::occupancy_map)
      .def_prop_ro("clock", &fg::Controller::clock)
      .def("reset", &fg::Controller::reset)
      .def("snapshot", &fg::Controller::snapshot,
           "The whole state -> ControllerState: restore() it here or into a Controller of the same "
           "parameters and the same inputs give the same Commands, to the bit.")
      .def("restore", &fg::Controller::restore, "state"_a,
           "Restores a snapshot (the parameters stay this controller's). ValueError naming the field, "
           "and nothing changed, if the snapshot's structural parameters differ.")
      .def("set_params", &fg::Controller::set_params, "params"_a,
           "New parameters from the next tick on, the state kept. ValueError naming the field, and "
           "nothing changed, for an invalid set or a changed structural parameter (docs/parameters.md).")
      .def_prop_ro("last", &fg::Controller::last)
      .def_prop_ro("params", &fg::Controller::params);

  nb::class_<fg::EventDriverParams>(m, "EventDriverParams", "The stamped-input policy's parameters.")
      .def(nb::init<>())
      .def_rw("scan_delay", &fg::EventDriverParams::scan_delay)
      .def_rw("silence", &fg::EventDriverParams::silence)
      .def_rw("nominal_dt", &fg::EventDriverParams::nominal_dt)
      .def_rw("scan_capacity", &fg::EventDriverParams::scan_capacity)
      .def("validate", &fg::EventDriverParams::validate);
  nb::class_<fg::AppliedScan>(m, "AppliedScan", "A scan a joint state applied: its stamp [ns], the map's stats.")
      .def_ro("stamp", &fg::AppliedScan::stamp)
      .def_ro("stats", &fg::AppliedScan::stats);
  nb::class_<fg::EventDriverState>(m, "EventDriverState",
                                   "A snapshot of an EventDriver (EventDriver.snapshot()): its waiting scans and "
                                   "time reference; opaque and copyable.")
      .def(nb::init<const fg::EventDriverState&>(), "other"_a)
      .def("__copy__", [](const fg::EventDriverState& s) { return fg::EventDriverState(s); })
      .def("__deepcopy__", [](const fg::EventDriverState& s, nb::handle) { return fg::EventDriverState(s); }, "memo"_a);

  nb::class_<fg::EventDriver>(m, "EventDriver",
                              "The one policy by which stamped scans and joint states reach a Controller "
                              "(event_driver.hpp): the live ROS graph and a bag's replay drive it alike.")
      .def(nb::init<fg::Controller&, const fg::EventDriverParams&>(), "controller"_a, "params"_a,
           nb::keep_alive<1, 2>())
      .def("push_scan",
           [](fg::EventDriver& d, std::int64_t stamp, std::int64_t apply_at, const InputVector& ranges,
              double angle_min, double angle_max, double angle_increment) {
             std::vector<double> buffer;  // the driver copies the ranges
             return d.push_scan(stamp, apply_at, scan_view(ranges, buffer, angle_min, angle_max, angle_increment));
           },
           "stamp"_a, "apply_at"_a, "ranges"_a, "angle_min"_a, "angle_max"_a, "angle_increment"_a,
           "A scan stamped `stamp` [ns] for the first joint state stamped >= `apply_at`; False: "
           "dropped (too many beams) or the oldest waiting one was.")
      .def("joint_state", &fg::EventDriver::joint_state, "stamp"_a, "frame"_a, "gap"_a,
           nb::rv_policy::reference_internal,
           "A joint state stamped `stamp` [ns], `gap` [s] after the last by the caller's clock: its "
           "scans, then Controller.step with the policy's dt. The Command is the controller's own.")
      .def("slot", &fg::EventDriver::slot, "stamp"_a)
      .def("reset", &fg::EventDriver::reset)
      .def("snapshot", [](const fg::EventDriver& d) { return d.state(); },
           "The driver's state -> EventDriverState (its Controller's is Controller.snapshot()).")
      .def("restore", &fg::EventDriver::restore, "state"_a,
           "ValueError, and nothing changed, if the state is of another scan_capacity or max_beams.")
      .def_prop_ro("last_dt", &fg::EventDriver::last_dt)
      .def_prop_ro("restarted", &fg::EventDriver::restarted)
      .def_prop_ro("waiting", &fg::EventDriver::waiting)
      .def_prop_ro("applied",
                   [](const fg::EventDriver& d) {
                     std::vector<fg::AppliedScan> out;
                     for (size_t i = 0; i < d.applied_count(); ++i) out.push_back(d.applied(i));
                     return out;
                   })
      .def_prop_ro("params", &fg::EventDriver::params);
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "forceguide C++ core: force guidance of AZIMUT-3 (Fremy 2011).";
  m.attr("NUM_WHEELS") = fg::kNumWheels;
  bind_types(m);
  bind_geometry(m);
  bind_params(m);
  bind_filters(m);
  bind_components(m);
  bind_shared_control(m);
  bind_controller(m);
}
