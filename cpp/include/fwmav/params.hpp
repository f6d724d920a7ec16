// Vehicle parameters for the fwmav engine. All quantities are SI (m, kg, s, rad, N, V, A, W, K/°C).
// The Python layer (fwmav_swarm.vehicle) derives these from the YAML vehicle file, where every
// value carries its unit and its source in the thesis.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace fwmav {

constexpr int kMaxStrips = 32;
constexpr int kMaxDamperPlates = 8;
constexpr int kMaxContacts = 8;

// Operating mode of one vehicle.
enum class Mode : int {
  Free = 0,        // 6-DOF free flight
  Bench = 1,       // body clamped to a virtual six-axis load cell
  Prescribed = 2,  // body clamped, wing flap and pitch imposed as functions of time
};

// Wing model of one wing.
enum class WingModel : int {
  Plate = 0,      // rigid wing plate with passive pitch and aerodynamics
  ProofMass = 1,  // pure inertia about the shaft (sec. 3.4): no pitch, no aerodynamics
};

// Physical effects beyond the thesis's baseline model, each a named switch with parameters.
// The Python effect library (fwmav_swarm.effects) gives each a stable name, description and units.
enum Effect : int {
  kWindingTempCoeff = 0,      // p0 = alpha [1/K]: R = R0 (1 + alpha (T_w - T0)) (eq. 3.4)
  kBushingFrictionHeat = 1,   // p0 = m [W/rpm]: heat m*omega into the case node (sec. 3.6.3)
  kSpeedConvection = 2,       // p0 = slope [K/W/rpm]: R12 = R12_0 - slope*omega (eq. 3.5)
  kSpringAsymmetry = 3,       // p0 = a [-]: K = K_s (1 +- a/2) coiling/uncoiling (sec. 5.2)
  kSpringLimitStiffening = 4, // p0 = theta_lim [rad], p1 = gain [-] (sec. 5.2)
  kGearboxWear = 5,           // p0 = w [-]: eta_g -> eta_g (1 - w) (sec. 4.6.6, 5.2)
  kStrokePlaneCompliance = 6, // p0 = f_v [Hz], p1 = zeta [-]: vertical wing heave (sec. 2.4)
  kTwistLiftFactor = 7,       // p0 = lift factor [-], p1 = drag factor [-] (sec. 4.7.1)
  kWakeCapture = 8,           // p0 = gain [-], p1 = decay [fraction of period] (sec. 2.3)
  kStopperRebound = 9,        // p0 = restitution [-] of the pitch stoppers (sec. 2.4)
  kNumEffects = 10,
};

struct Effects {
  std::array<int, kNumEffects> on{};                    // 0/1 per effect
  std::array<double, kNumEffects> p0{};                 // first parameter
  std::array<double, kNumEffects> p1{};                 // second parameter
};

// Event bits reported per vehicle (sticky until cleared).
enum EventBits : std::int32_t {
  kEvDiverged = 1,
  kEvCaseLimit = 2,       // a motor case above case_limit_c (80 °C)
  kEvWindingLimit = 4,    // a motor winding above winding_limit_c (105 °C)
  kEvGroundContact = 8,
  kEvLanded = 16,
  kEvCrashed = 32,
  kEvStopperHit = 64,
};

struct VehicleParams {
  // ---- mode
  int mode = 0;                       // Mode
  std::array<int, 2> wing_model{{0, 0}};
  int aero_on = 1;                    // aerodynamic forces on the wings
  int motor_connected = 1;            // 0: open circuit, no current and no back-EMF
  int gravity_on = 1;
  int stoppers_on = 1;

  // ---- environment
  double rho = 1.2;                   // air density [kg/m^3]
  double g = 9.81;                    // gravity [m/s^2]
  double T_amb = 25.0;                // ambient temperature [°C]

  // ---- body (core body without moving wing parts and without dampers)
  double body_mass = 0.0;             // [kg]
  std::array<double, 3> body_com{{0, 0, 0}};      // CoM of the core body in the body frame [m]
  std::array<double, 6> body_inertia{{0, 0, 0, 0, 0, 0}};  // about its CoM: xx yy zz xy xz yz [kg m^2]

  // ---- wing geometry, identical for both wings (right wing is the mirror image)
  std::array<double, 3> hinge{{0, 0, 0}};  // left-wing shaft point [m]; right wing mirrored in y
  int n_strips = 0;
  std::vector<double> strip_r;        // distance of strip centre from the shaft axis [m]
  std::vector<double> strip_chord;    // chord [m]
  std::vector<double> strip_dr;       // strip width [m]
  double x0_hat = 0.0;                // pitch axis as fraction of chord from the leading edge
  double cop_hat = 0.5;               // chordwise fraction where forces act
  // moving wing plate (pitches and flaps), in wing coordinates (span, chord, normal) from the hinge
  double wing_mass = 0.0;             // [kg]
  std::array<double, 3> wing_com{{0, 0, 0}};       // [m]
  std::array<double, 6> wing_inertia{{0, 0, 0, 0, 0, 0}};  // about its CoM: ss cc nn sc sn cn [kg m^2]
  double hub_inertia = 0.0;           // flap-only inertia about the shaft (offset rod, coupler) [kg m^2]
  double proof_mass_inertia = 0.0;    // inertia of the proof mass about the shaft [kg m^2]
  double pitch_inertia = 0.0;         // plate inertia about the pitch axis (stopper damping) [kg m^2]

  // ---- actuator (eq. 2.4), per motor index 0 = left, 1 = right
  double gear_ratio = 25.0;           // N_g
  double gear_eff = 0.6;              // eta_g
  std::array<double, 2> k_a{{9.4e-4, 9.4e-4}};   // motor constant [N m/A]
  double R0 = 12.5;                   // winding resistance at T0 [Ohm]
  double T0 = 25.0;                   // reference temperature of R0 [°C]
  double J_m = 6e-10;                 // rotor inertia [kg m^2]
  std::array<double, 2> b_m{{8e-6, 8e-6}};       // viscous friction at the output [N m s/rad]
  double K_s = 0.018;                 // torsional spring [N m/rad]
  double V_supply = 17.5;             // motor driver supply [V]
  // current loop (Drive.raw = 2, sec. 6.2): V = V_cmd + kp e + ki int(e), e = V_cmd/R0 - I
  double cl_kp = 3.0;                 // proportional gain [V/A] (thesis P = 3)
  double cl_ki = 12500.0;             // integral gain [V/(A s)]: thesis I = 4e-6 read as the LabVIEW
                                      // integral time Ti = 4e-6 min = 0.24 ms, ki = P/Ti

  // ---- flexure and stoppers
  double K_w = 3e-4;                  // flexure stiffness [N m/rad]
  double b_w = 1e-7;                  // flexure damping [N m s/rad]
  double phi_stop = 0.785398163397448; // stopper angle [rad]
  double k_stop = 0.02;               // stopper contact stiffness [N m/rad]
  double e_stop = 0.05;               // stopper restitution without the rebound effect [-]

  // ---- thermal (Table 3.5 tuned, eq. 3.3-3.5)
  double C1 = 0.057;                  // winding node [J/K]
  double C23 = 0.381;                 // case node [J/K]
  double C23_heatsink = 0.762;        // case node with heatsink [J/K]
  double R12_0 = 33.29;               // windings -> case at rest [K/W]
  double R12_min = 1.0;               // lower clamp of R12 [K/W]
  double R4 = 154.76;                 // case -> air [K/W]
  double R_fin = 467.38;              // heatsink [K/W]
  int heatsink = 0;
  double omega_filter_tau = 0.1;      // time constant of the effective-speed filter [s]
  double case_limit_c = 80.0;
  double winding_limit_c = 105.0;

  // ---- dampers (sec. 5.4): flat plates, quadratic drag at their centres
  int n_damper_plates = 0;
  std::vector<double> damper_center;  // 3 per plate [m]
  std::vector<double> damper_normal;  // 3 per plate, unit
  std::vector<double> damper_area;    // [m^2]
  double damper_cd = 1.28;            // flat-plate drag coefficient [-]

  // ---- ground contact
  int n_contacts = 0;
  std::vector<double> contact_points; // 3 per point, body frame [m]
  double ground_k = 50.0;             // [N/m] per point
  double ground_c = 0.5;              // [N s/m] per point
  double ground_mu = 0.6;             // friction coefficient
  double crash_speed = 1.0;           // normal impact speed that counts as a crash [m/s]

  // ---- prescribed kinematics (Mode::Prescribed)
  double pk_freq = 21.0;              // [Hz]
  double pk_theta_amp = 1.15191730631626;  // flap amplitude (half pk-pk) [rad]
  double pk_theta_mean = 0.0;         // [rad]
  double pk_phi_amp = 0.785398163397448;   // pitch amplitude [rad]
  double pk_phi_sharpness = 3.0;      // kappa of phi = A tanh(kappa cos)/tanh(kappa)

  Effects effects;
};

}  // namespace fwmav
