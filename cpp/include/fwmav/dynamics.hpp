// Equations of motion of one vehicle: body (6 DOF), two wings (flap theta, passive pitch phi),
// two resonant actuators and their thermal nodes. Kane's method over generalized speeds
// u = [v_body(3), omega_body(3), thetadot_L, phidot_L, thetadot_R, phidot_R]; see docs/model.md.
#pragma once
#include "fwmav/fields.hpp"
#include "fwmav/params.hpp"

namespace fwmav {

// Layout of the per-vehicle continuous state vector (FWMAV_STATE_SLOTS): sx::kPos, sx::kQuat, ...
// are the slots' first indices, sx::kN the length.
namespace sx {
enum Slot : int {
#define FWMAV_X(offset, name, width, unit, doc) slot_##name,
  FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
  kNumSlots
};
constexpr int kWidth[kNumSlots] = {
#define FWMAV_X(offset, name, width, unit, doc) width,
    FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
};
constexpr int offset_of(int slot) {
  int o = 0;
  for (int j = 0; j < slot; ++j) o += kWidth[j];
  return o;
}
#define FWMAV_X(offset, name, width, unit, doc) constexpr int offset = offset_of(slot_##name);
FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
constexpr int kN = offset_of(kNumSlots);
}  // namespace sx

// How the motor voltage is set (FWMAV_DRIVE_MODES).
enum class DriveMode : int {
#define FWMAV_X(cpp, pyname, value, doc) cpp = value,
  FWMAV_DRIVE_MODES(FWMAV_X)
#undef FWMAV_X
};

// Drive command of one vehicle (held constant over a call to step()).
// DriveMode::CurrentLoop (sec. 6.2): the engine runs a digital PI per motor once per substep (its
// state lives in Engine::cl_*) and passes the held voltage to derivative() as a DriveMode::Volts
// drive.
struct Drive {
  DriveMode mode = DriveMode::Sine;
  double vpp[2] = {0, 0};                // driver input peak-to-peak [V]
  double vb[2] = {2.5, 2.5};             // driver input bias [V] (2.5 = zero output)
  double freq[2] = {23, 23};             // [Hz]
  double phase[2] = {0, 0};              // phase offset [rad], wing coordinates
  double v_raw[2] = {0, 0};              // motor voltage in DriveMode::Volts [V]
  double wind[3] = {0, 0, 0};            // world-frame wind [m/s]
};

// Instantaneous outputs of one derivative evaluation.
struct Outputs {
  double voltage[2];       // motor terminal voltage [V]
  double current[2];       // motor current [A]
  double p_elec[2];        // electrical power V*I [W]
  double p_aero;           // aerodynamic power delivered to the air by both wings [W]
  double lc_force[3];      // bench: force the vehicle applies to the load cell, tared [N]
  double lc_torque[3];     // bench: torque about the body origin, tared [N m]
  double wing_force[6];    // aerodynamic force per wing in body frame (L xyz, R xyz) [N]
  double motor_torque[2];  // actuator torque at the output, eq. 2.4 without inertia [N m]
  int contact;             // any ground contact point penetrating
  double contact_speed;    // max normal approach speed of penetrating points [m/s]
  int stopper;             // a wing in stopper contact
};

// Digital PI current loop of one motor (sec. 6.2), one update per substep (zero-order hold).
// v_cmd: driver output the sine command asks for [V]; i_ref = v_cmd / R_nominal (Ohm's law);
// i_meas: sensed current [A]; integral: state [A s], updated in place (conditional integration:
// frozen while the output is saturated and the error would drive it further). Returns the
// voltage to hold over the substep, within +-v_supply.
double current_loop_update(double v_cmd, double r_nominal, double i_meas, double kp, double ki,
                           double v_supply, double dt, double& integral, double& i_ref);

// Current through motor m at state x when the voltage v is applied (the current sensor's reading).
double motor_current(const VehicleParams& p, const double* x, int m, double v);

// Driver output voltage the sine command of eq. 6.1 asks for at state x (sec. 4.6.5) [V].
double commanded_voltage(const VehicleParams& p, const Drive& d, const double* x, int m);

// Wing kinematics imposed in Mode::Prescribed at time t: angles, rates, accelerations.
void prescribed_kinematics(const VehicleParams& p, double t, double th[3], double ph[3]);

// State derivative dx = f(t, x) and outputs. wake_t_rev: time of each wing's last stroke reversal.
void derivative(const VehicleParams& p, const Drive& d, double t, const double* x,
                const double wake_t_rev[2], double* dx, Outputs& out);

// Total mechanical energy (kinetic incl. rotor, springs, flexure, stoppers, gravity) [J].
double mechanical_energy(const VehicleParams& p, const double* x);

}  // namespace fwmav
