// `simulation.fidelity: averaged` in C++: one control period of N stroke-averaged vehicles
// (python/fwmav_swarm/averaged.py holds the model's derivation, its fitting on the full engine and
// the NumPy twin of these equations that tests/test_averaged_kernel.py checks this code against).
//
// The model is a rigid body per vehicle driven by its calibrated stroke-averaged wrench map, linear
// air damping, gravity and a ground that stops it upright, plus the two thermal nodes of each motor
// fed by the stroke-mean I^2 and effective speed maps. It is integrated in n_sub equal semi-implicit
// Euler steps per period (about 3 per 23 Hz wing beat), so the whole step of one vehicle is a few
// hundred floating-point operations: the arrays stay in the caller's numpy memory (structure of
// arrays over vehicles, row-major (N, width)) and this code reads and writes them in place.
//
// Every array is declared once, in the tables below; the bindings check each one's shape and type
// from the same table, and Python reads the table (`_engine.AVERAGED_FIELDS`) to build them.
#pragma once

#include <cstdint>

namespace fwmav {

// X(name, width, unit, doc): per-vehicle parameters, read only, (N, width) float64.
#define FWMAV_AVERAGED_PARAMS(X)                                                                       \
  X(mass, 1, "kg", "flight mass")                                                                      \
  X(inertia, 3, "kg m^2", "principal inertia, body plus stroke-averaged wings")                        \
  X(force_damping, 9, "N/(m/s)", "d F_body / d v_air,body, row-major 3 x 3")                           \
  X(torque_velocity, 9, "N m/(m/s)", "d tau_body / d v_air,body, row-major 3 x 3")                     \
  X(rate_damping, 3, "N m/(rad/s)", "d tau / d omega per body axis (negative)")                        \
  X(gravity, 1, "m/s^2", "g (0 with gravity off)")                                                     \
  X(rest_height, 1, "m", "CoM height resting upright on the ground")                                   \
  X(crash_speed, 1, "m/s", "sink speed at first contact above which it is a crash")                    \
  X(wrench_coef, 36, "N, N m", "calibration map per wing: (F_z, tau_x, tau_y) x 6 quadratic coefficients") \
  X(vpp_lo, 2, "V", "bottom of the calibrated V_pp range per wing")                                    \
  X(low_exponent, 1, "-", "below the range the wrench falls off as (V_pp / V_pp,lo)^k")                \
  X(flight_lift, 1, "-", "free-flight / bench lift at the trim drive (scales F_z)")                    \
  X(current_sq_coef, 12, "A^2", "stroke-mean I^2 per wing, 6 quadratic coefficients")                  \
  X(p_elec_coef, 12, "W", "stroke-mean electrical power per motor, 6 quadratic coefficients")          \
  X(omega_eff_coef, 12, "rpm", "effective motor speed per motor, 6 quadratic coefficients")           \
  X(R0, 1, "ohm", "winding resistance at T0")                                                          \
  X(T0, 1, "degC", "reference temperature of R0")                                                      \
  X(T_amb, 1, "degC", "ambient temperature")                                                           \
  X(alpha, 1, "1/K", "winding resistance temperature coefficient (0 with the effect off)")             \
  X(R12_0, 1, "K/W", "winding-to-case thermal resistance at rest")                                     \
  X(convection, 1, "K/W/rpm", "its fall with the effective speed (0 with the effect off)")             \
  X(R12_min, 1, "K/W", "its floor")                                                                    \
  X(C1, 1, "J/K", "winding heat capacity")                                                             \
  X(bushing_heat, 1, "W/rpm", "bushing friction heat into the case (0 with the effect off)")           \
  X(R_case, 1, "K/W", "case-to-ambient thermal resistance (with the heat sink's fins if fitted)")      \
  X(C23, 1, "J/K", "case heat capacity (with the heat sink if fitted)")                                \
  X(case_limit, 1, "degC", "case temperature of the case_limit event")                                 \
  X(winding_limit, 1, "degC", "winding temperature of the winding_limit event")

// X(name, width, unit, doc): the held commands and the air, read only, (N, width) float64.
#define FWMAV_AVERAGED_INPUTS(X)                                                                       \
  X(vpp, 2, "V", "commanded peak-to-peak drive amplitude per wing")                                    \
  X(vb, 2, "V", "commanded driver bias per wing (2.5 = neutral)")                                      \
  X(wind, 3, "m/s", "air velocity at the vehicle, world frame")

// X(name, width, unit, doc): state and outputs, read and written, (N, width) float64.
#define FWMAV_AVERAGED_STATE(X)                                                                        \
  X(pos, 3, "m", "CoM position, world frame")                                                          \
  X(vel, 3, "m/s", "CoM velocity, body frame")                                                         \
  X(omega, 3, "rad/s", "body rates")                                                                   \
  X(quat, 4, "-", "attitude w, x, y, z (body to world)")                                               \
  X(T_winding, 2, "degC", "winding temperature per motor")                                             \
  X(T_case, 2, "degC", "case temperature per motor")                                                   \
  X(time, 1, "s", "simulated time")                                                                    \
  X(current, 2, "A", "stroke-rms motor current of the held commands")                                  \
  X(p_elec, 2, "W", "stroke-mean electrical power of the held commands")                               \
  X(omega_eff, 2, "rpm", "effective motor speed of the held commands")                                 \
  X(acc_time, 1, "s", "accumulated integration time (means)")                                          \
  X(acc_p_elec, 2, "J", "accumulated electrical energy per motor")                                     \
  X(acc_current_sq, 2, "A^2 s", "accumulated I^2 dt per motor")

constexpr double kAveragedNeutralVb = 2.5;   // [V] driver bias of zero output (motor_driver.DRIVER_NEUTRAL_V)

// Pointers into the caller's arrays (row-major, vehicle i's row at i * width), one per table entry,
// plus the contact points (N, n_contacts, 3) in the body frame, the event bits and the active flags
// (N,) int64 (a vehicle with active 0 is frozen).
struct AveragedArrays {
#define FWMAV_X(name, width, unit, doc) const double* name = nullptr;
  FWMAV_AVERAGED_PARAMS(FWMAV_X)
  FWMAV_AVERAGED_INPUTS(FWMAV_X)
#undef FWMAV_X
#define FWMAV_X(name, width, unit, doc) double* name = nullptr;
  FWMAV_AVERAGED_STATE(FWMAV_X)
#undef FWMAV_X
  const double* contacts = nullptr;
  int n_contacts = 0;
  std::int64_t* events = nullptr;
  std::int64_t* active = nullptr;
};

// Advances every vehicle k substeps of dt with the held commands, as n_sub equal steps of
// h = k dt / n_sub (n_sub >= 1 when k > 0), and writes a snapshot of each vehicle after each substep
// count at[j] (ascending, in 1..k) into snap, (n_at, n, snap_width) row-major, with the Engine's
// snapshot columns (Engine::kSnap*): pos, quat, omega, T_case interpolated linearly between the step
// ends (quaternions normalised), time, current; theta, phi zero (no wings). Vehicles are independent;
// each is computed by the same code whatever n, so the result of a vehicle does not depend on the
// others or on the thread count. Throws std::invalid_argument on bad k, n_sub or at.
void averaged_step(int n, const AveragedArrays& a, int k, double dt, int n_sub, const std::int64_t* at, int n_at,
                   double* snap, int n_threads);

}  // namespace fwmav
