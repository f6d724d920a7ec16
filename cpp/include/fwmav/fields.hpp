// The engine's interface, declared once (X-macro tables, as MuJoCo's include/mujoco/mjxmacro.h).
//
// Every table below is a macro taking another macro X and applying it to each row. The engine
// expands them into its declarations (VehicleParams members in params.hpp, the sx:: state offsets
// in dynamics.hpp, the Engine's per-vehicle buffers in engine.hpp); the bindings
// (cpp/bindings/module.cpp) expand the same tables into the Python accessors, the zero-copy views
// and the exports PARAM_FIELDS, STATE_LAYOUT, Mode, WingModel, DriveMode, Effect and EVENT_BITS,
// which fwmav_swarm (engine_params.py, effects.py, swarm.py, reference.py) reads instead of keeping
// copies. Adding a parameter, a state slot or an effect is one row here.
//
// All quantities SI (m, kg, s, rad, N, V, A, W, K; temperatures in °C).
#pragma once
#include <array>
#include <vector>

namespace fwmav {

constexpr int kMaxStrips = 32;
constexpr int kMaxDamperPlates = 8;
constexpr int kMaxContacts = 8;

// Field types of VehicleParams (single tokens, so that they pass through a macro argument).
namespace ft {
using int2 = std::array<int, 2>;
using real2 = std::array<double, 2>;
using real3 = std::array<double, 3>;
using real6 = std::array<double, 6>;
using reals = std::vector<double>;
}  // namespace ft

// ---- Vehicle parameters: X(type, name, unit, doc, default...)
// The defaults are the shipped default vehicle (python/fwmav_swarm/data/vehicles/thesis_3g2.yaml,
// converted to SI as fwmav_swarm.units does) wherever the YAML gives the value directly;
// tests/test_one_source.py checks every such field against fwmav_swarm.engine_params. Fields the
// Python layer derives (body and wing rigid-body data, strips, dampers, contacts, b_m) default to
// zero / empty; fields the YAML does not carry (switches, current-loop gains, prescribed
// kinematics) have their engine default here.
#define FWMAV_PARAM_FIELDS(X)                                                                       \
  /* ---- mode */                                                                                  \
  X(int, mode, "-", "operating mode (Mode: 0 free, 1 bench, 2 prescribed)", 0)                      \
  X(ft::int2, wing_model, "-", "wing model per wing (WingModel: 0 plate, 1 proof mass)", {0, 0})   \
  X(int, aero_on, "-", "aerodynamic forces on the wings (0/1)", 1)                                  \
  X(int, motor_connected, "-", "0: open circuit, no current and no back-EMF", 1)                    \
  X(int, gravity_on, "-", "gravity (0/1)", 1)                                                       \
  X(int, stoppers_on, "-", "pitch stoppers (0/1)", 1)                                               \
  /* ---- environment */                                                                           \
  X(double, rho, "kg/m^3", "air density", 1.2)                                                      \
  X(double, g, "m/s^2", "gravity", 9.81)                                                            \
  X(double, T_amb, "degC", "ambient temperature", 25.0)                                             \
  /* ---- body (core body without moving wing parts, dampers folded in by the Python layer) */     \
  X(double, body_mass, "kg", "mass of the non-flapping body (derived)", 0.0)                        \
  X(ft::real3, body_com, "m", "CoM of the core body in the body frame (derived)", {0, 0, 0})       \
  X(ft::real6, body_inertia, "kg*m^2", "body inertia about its CoM: xx yy zz xy xz yz (derived)",  \
    {0, 0, 0, 0, 0, 0})                                                                             \
  /* ---- wing geometry, identical for both wings (right wing is the mirror image) */              \
  X(ft::real3, hinge, "m", "left-wing shaft point; right wing mirrored in y", {0.0, 0.004, 0.01})  \
  X(int, n_strips, "-", "number of blade-element strips (derived)", 0)                              \
  X(ft::reals, strip_r, "m", "distance of each strip centre from the shaft axis (derived)", {})    \
  X(ft::reals, strip_chord, "m", "chord of each strip (derived)", {})                               \
  X(ft::reals, strip_dr, "m", "width of each strip (derived)", {})                                  \
  X(double, x0_hat, "-", "pitch axis as fraction of chord from the leading edge", 0.0)              \
  X(double, cop_hat, "-", "chordwise fraction where the forces act", 0.5)                           \
  X(double, wing_mass, "kg", "mass of the moving wing plate (derived)", 0.0)                        \
  X(ft::real3, wing_com, "m", "wing-plate CoM in wing coordinates span, chord, normal (derived)",   \
    {0, 0, 0})                                                                                      \
  X(ft::real6, wing_inertia, "kg*m^2", "wing plate about its CoM: ss cc nn sc sn cn (derived)",    \
    {0, 0, 0, 0, 0, 0})                                                                             \
  X(double, hub_inertia, "kg*m^2", "flap-only inertia about the shaft (offset rod, coupler)", 6.0e-8) \
  X(double, proof_mass_inertia, "kg*m^2", "inertia of the proof mass about the shaft", 0.0)        \
  X(double, pitch_inertia, "kg*m^2", "plate + added-air inertia about the pitch axis (derived)", 0.0) \
  /* ---- actuator (eq. 2.4), per motor index 0 = left, 1 = right */                               \
  X(double, gear_ratio, "-", "gear ratio N_g", 25.0)                                                \
  X(double, gear_eff, "-", "gearbox efficiency eta_g", 0.6)                                         \
  X(ft::real2, k_a, "N*m/A", "motor constant per motor", {9.44e-4, 9.44e-4})                        \
  X(double, R0, "ohm", "winding resistance at T0", 12.5)                                            \
  X(double, T0, "degC", "reference temperature of R0", 25.0)                                        \
  X(double, J_m, "kg*m^2", "rotor inertia", 1.02e-9)                                                \
  X(ft::real2, b_m, "N*m*s/rad", "viscous friction at the output per motor (derived)", {0.0, 0.0}) \
  X(double, K_s, "N*m/rad", "torsional spring (18 N mm/rad)", 18.0 * 1e-3)                          \
  X(double, V_supply, "V", "motor driver supply", 17.5)                                             \
  /* current loop (DriveMode::CurrentLoop, sec. 6.2): V = V_cmd + kp e + ki int(e), e = V_cmd/R0 - I */ \
  X(double, cl_kp, "V/A", "current-loop proportional gain (thesis P = 3)", 3.0)                     \
  /* thesis I = 4e-6 read as the LabVIEW integral time Ti = 4e-6 min = 0.24 ms, ki = P/Ti */        \
  X(double, cl_ki, "V/(A*s)", "current-loop integral gain", 12500.0)                                \
  /* ---- flexure and stoppers */                                                                  \
  X(double, K_w, "N*m/rad", "flexure stiffness", 2.5e-4)                                            \
  X(double, b_w, "N*m*s/rad", "flexure damping", 1e-7)                                              \
  X(double, phi_stop, "rad", "stopper angle (45 deg)", 45.0 * (3.14159265358979323846 / 180.0))     \
  X(double, k_stop, "N*m/rad", "stopper contact stiffness", 0.05)                                   \
  X(double, e_stop, "-", "stopper restitution without the stopper_rebound effect", 0.05)            \
  /* ---- thermal (Table 3.5 tuned, eq. 3.3-3.5) */                                                \
  X(double, C1, "J/K", "winding node heat capacity", 0.057)                                         \
  X(double, C23, "J/K", "case node heat capacity", 0.381)                                           \
  X(double, C23_heatsink, "J/K", "case node heat capacity with heatsink", 0.762)                    \
  X(double, R12_0, "K/W", "windings -> case at rest", 33.29)                                        \
  X(double, R12_min, "K/W", "lower clamp of R12", 1.0)                                              \
  X(double, R4, "K/W", "case -> air", 154.76)                                                       \
  X(double, R_fin, "K/W", "heatsink", 467.38)                                                       \
  X(int, heatsink, "-", "heatsink fitted (0/1)", 0)                                                 \
  X(double, omega_filter_tau, "s", "time constant of the effective-speed filter", 0.1)             \
  X(double, case_limit_c, "degC", "case temperature that raises the case_limit event", 80.0)       \
  X(double, winding_limit_c, "degC", "winding temperature that raises winding_limit", 105.0)       \
  /* ---- dampers (sec. 5.4): flat plates, quadratic drag at their centres */                      \
  X(int, n_damper_plates, "-", "number of damper plates (derived)", 0)                              \
  X(ft::reals, damper_center, "m", "3 per plate (derived)", {})                                     \
  X(ft::reals, damper_normal, "-", "3 per plate, unit (derived)", {})                               \
  X(ft::reals, damper_area, "m^2", "area per plate (derived)", {})                                  \
  X(double, damper_cd, "-", "flat-plate drag coefficient", 1.28)                                    \
  /* ---- ground contact */                                                                        \
  X(int, n_contacts, "-", "number of ground contact points (derived)", 0)                           \
  X(ft::reals, contact_points, "m", "3 per point, body frame (derived)", {})                        \
  X(double, ground_k, "N/m", "ground stiffness per contact point", 50.0)                            \
  X(double, ground_c, "N*s/m", "ground damping per contact point", 0.5)                             \
  X(double, ground_mu, "-", "ground friction coefficient", 0.6)                                     \
  X(double, crash_speed, "m/s", "normal impact speed that counts as a crash", 1.0)                  \
  /* ---- prescribed kinematics (Mode::Prescribed) */                                              \
  X(double, pk_freq, "Hz", "prescribed flapping frequency", 21.0)                                   \
  X(double, pk_theta_amp, "rad", "prescribed flap amplitude (half pk-pk)", 1.15191730631626)       \
  X(double, pk_theta_mean, "rad", "prescribed mean flap angle", 0.0)                                \
  X(double, pk_phi_amp, "rad", "prescribed pitch amplitude", 0.785398163397448)                     \
  X(double, pk_phi_sharpness, "-", "kappa of phi = A tanh(kappa cos)/tanh(kappa)", 3.0)

// ---- Continuous state of one vehicle, in this order: X(offset_name, name, width, unit, doc)
// sx::<offset_name> is the slot's first index; the Engine keeps one (N, width) buffer per slot,
// named <name>.
#define FWMAV_STATE_SLOTS(X)                                                                        \
  X(kPos, pos, 3, "m", "world position of the body-frame origin")                                   \
  X(kQuat, quat, 4, "-", "attitude quaternion w, x, y, z (body -> world)")                          \
  X(kVel, vel, 3, "m/s", "velocity of the origin in body coordinates")                              \
  X(kOmega, omega, 3, "rad/s", "angular velocity in body coordinates")                              \
  X(kTheta, theta, 2, "rad", "flap angle L, R")                                                     \
  X(kPhi, phi, 2, "rad", "pitch angle L, R")                                                        \
  X(kThetaDot, theta_dot, 2, "rad/s", "flap rate L, R")                                             \
  X(kPhiDot, phi_dot, 2, "rad/s", "pitch rate L, R")                                                \
  X(kTw, T_w, 2, "degC", "winding temperature L, R")                                                \
  X(kTc, T_c, 2, "degC", "case temperature L, R")                                                   \
  X(kOmegaEff, omega_eff, 2, "rpm", "filtered |thetadot| (effective speed) L, R")                   \
  X(kDrivePhase, drive_phase, 2, "rad", "drive oscillator phase L, R")                              \
  X(kHeave, heave, 2, "m", "vertical wing heave (stroke_plane_compliance) L, R")                    \
  X(kHeaveDot, heave_dot, 2, "m/s", "vertical wing heave rate L, R")

// ---- Other per-vehicle buffers of the Engine (double): X(name, width, unit, doc)
#define FWMAV_ENGINE_BUFFERS(X)                                                                     \
  X(time, 1, "s", "simulated time")                                                                 \
  X(wake_t_rev, 2, "s", "time of the last stroke reversal per wing")                                \
  /* discrete current-loop state per motor (DriveMode::CurrentLoop), updated once per substep */   \
  X(cl_integral, 2, "A*s", "current loop: integral of the current error")                           \
  X(cl_voltage, 2, "V", "current loop: voltage held over the last substep")                         \
  X(cl_i_ref, 2, "A", "current loop: last set point V_cmd/R0")                                      \
  X(cl_i_meas, 2, "A", "current loop: last sensed current")

// ---- Instantaneous outputs at the current state (Engine buffers, double): X(name, width, unit, doc)
#define FWMAV_OUTPUT_BUFFERS(X)                                                                     \
  X(voltage, 2, "V", "motor terminal voltage")                                                      \
  X(current, 2, "A", "motor current")                                                               \
  X(p_elec, 2, "W", "electrical power V*I")                                                         \
  X(motor_torque, 2, "N*m", "actuator torque at the output")                                        \
  X(p_aero, 1, "W", "aerodynamic power of both wings")                                              \
  X(lc_force, 3, "N", "bench: force on the load cell, tared")                                       \
  X(lc_torque, 3, "N*m", "bench: torque about the body origin, tared")                              \
  X(wing_force, 6, "N", "aerodynamic force per wing, body frame (L xyz, R xyz)")

// ---- Time integrals since reset_accumulators() (RK4-weighted): X(name, width, unit, doc)
#define FWMAV_ACCUMULATOR_BUFFERS(X)                                                                \
  X(acc_time, 1, "s", "integrated time")                                                            \
  X(acc_lc_force, 3, "N*s", "integral of lc_force")                                                 \
  X(acc_lc_torque, 3, "N*m*s", "integral of lc_torque")                                             \
  X(acc_wing_force, 6, "N*s", "integral of wing_force")                                             \
  X(acc_p_elec, 2, "J", "integral of p_elec")                                                       \
  X(acc_current_sq, 2, "A^2*s", "integral of current^2")                                            \
  X(acc_abs_theta_dot, 2, "rad", "integral of |theta_dot|")                                         \
  X(acc_p_aero, 1, "J", "integral of p_aero")

// ---- Enumerations: X(CppName, python_name, value, doc)
#define FWMAV_MODES(X)                                                                              \
  X(Free, free, 0, "6-DOF free flight")                                                             \
  X(Bench, bench, 1, "body clamped to a virtual six-axis load cell")                                \
  X(Prescribed, prescribed, 2, "body clamped, wing flap and pitch imposed as functions of time")

#define FWMAV_WING_MODELS(X)                                                                        \
  X(Plate, plate, 0, "rigid wing plate with passive pitch and aerodynamics")                        \
  X(ProofMass, proof_mass, 1, "pure inertia about the shaft (sec. 3.4): no pitch, no aerodynamics")

#define FWMAV_DRIVE_MODES(X)                                                                        \
  X(Sine, sine, 0, "sinusoidal driver input (eq. 6.1)")                                             \
  X(Volts, volts, 1, "raw motor terminal volts")                                                    \
  X(CurrentLoop, current_loop, 2, "eq. 6.1 through the closed current loop (sec. 6.2)")

// ---- Physical effects beyond the thesis's baseline model, each a named switch with up to two
// parameters, in index order: X(name, doc). The names are fwmav_swarm.effects' stable names.
#define FWMAV_EFFECTS(X)                                                                            \
  X(winding_temp_coeff, "p0 = alpha [1/K]: R = R0 (1 + alpha (T_w - T0)) (eq. 3.4)")                \
  X(bushing_friction_heat, "p0 = m [W/rpm]: heat m*omega into the case node (sec. 3.6.3)")          \
  X(speed_dependent_convection, "p0 = slope [K/W/rpm]: R12 = R12_0 - slope*omega (eq. 3.5)")        \
  X(spring_asymmetry, "p0 = a [-]: K = K_s (1 +- a/2) coiling/uncoiling (sec. 5.2)")                \
  X(spring_deflection_limit, "p0 = theta_lim [rad], p1 = gain [-]: stiffening past it (sec. 5.2)")  \
  X(gearbox_wear, "p0 = w [-]: eta_g -> eta_g (1 - w) (sec. 4.6.6, 5.2)")                           \
  X(stroke_plane_compliance, "p0 = f_v [Hz], p1 = zeta [-]: vertical wing heave (sec. 2.4)")        \
  X(twist_lift_factor, "p0 = lift factor [-], p1 = drag factor [-] (sec. 4.7.1)")                   \
  X(wake_capture, "p0 = gain [-], p1 = decay [fraction of period] (sec. 2.3)")                      \
  X(stopper_rebound, "p0 = restitution [-] of the pitch stoppers (sec. 2.4)")

// ---- Event bits reported per vehicle (sticky until cleared): X(CppName, python_name, bit, doc)
#define FWMAV_EVENTS(X)                                                                             \
  X(kEvDiverged, diverged, 1, "the state left its bounds; the vehicle is frozen")                   \
  X(kEvCaseLimit, case_limit, 2, "a motor case above case_limit_c")                                 \
  X(kEvWindingLimit, winding_limit, 4, "a motor winding above winding_limit_c")                     \
  X(kEvGroundContact, ground_contact, 8, "a contact point below the ground")                        \
  X(kEvLanded, landed, 16, "on the ground and at rest")                                             \
  X(kEvCrashed, crashed, 32, "touched down faster than crash_speed")                                \
  X(kEvStopperHit, stopper_hit, 64, "a wing on its pitch stopper")

}  // namespace fwmav
