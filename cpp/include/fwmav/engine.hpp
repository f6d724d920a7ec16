// Batched engine: N vehicles, state stored as structure-of-arrays, RK4 substeps, threads across
// vehicles. No Python in here: the bindings in cpp/bindings expose the buffers to numpy.
#pragma once
#include <cstdint>
#include <vector>

#include "fwmav/dynamics.hpp"
#include "fwmav/params.hpp"

namespace fwmav {

class Engine {
 public:
  Engine(std::vector<VehicleParams> params, double dt);

  int size() const { return n_; }
  double dt() const { return dt_; }
  void set_dt(double dt);

  // Advances every active vehicle by k substeps of dt using n_threads threads (0 = all cores).
  void step(int k, int n_threads);
  // As step(), and after each substep count listed in `at` (ascending, each in 1..k) writes a
  // snapshot of every vehicle into `snap`, (at.size(), N, kSnapWidth) row-major, fields in the
  // order of SnapField. Lets a caller take sensor frames inside one long call instead of
  // splitting it. A vehicle that is (or becomes) inactive repeats its frozen state.
  enum SnapField { kSnapTime = 0, kSnapPos = 1, kSnapQuat = 4, kSnapOmega = 8, kSnapTheta = 11,
                   kSnapPhi = 13, kSnapTc = 15, kSnapCurrent = 17, kSnapWidth = 19 };
  void step_sampled(int k, const std::vector<int>& at, int n_threads, double* snap);
  // Recomputes the instantaneous outputs at the current state (done at the end of step()).
  void compute_outputs(int n_threads);
  void reset_accumulators();
  // Re-initialises vehicle i to rest: upright at `pos`, wings at zero, motors at ambient.
  void reset_vehicle(int i, const double pos[3]);
  double energy(int i) const;

  const VehicleParams& params(int i) const { return params_[i]; }
  void set_params(int i, const VehicleParams& p);
  Drive& drive(int i) { return drive_[i]; }

  // ---- state, structure-of-arrays over vehicles (row i = vehicle i)
  std::vector<double> time;         // (N)      [s]
  std::vector<double> pos;          // (N,3)    world position [m]
  std::vector<double> quat;         // (N,4)    w x y z
  std::vector<double> vel;          // (N,3)    body-frame velocity [m/s]
  std::vector<double> omega;        // (N,3)    body-frame angular velocity [rad/s]
  std::vector<double> theta, phi, theta_dot, phi_dot;  // (N,2) [rad], [rad/s]
  std::vector<double> T_w, T_c;     // (N,2)    [°C]
  std::vector<double> omega_eff;    // (N,2)    [rpm]
  std::vector<double> drive_phase;  // (N,2)    [rad]
  std::vector<double> heave, heave_dot;  // (N,2) [m], [m/s]
  std::vector<double> wake_t_rev;   // (N,2)    time of last stroke reversal [s]
  // ---- discrete current-loop state per motor (Drive.raw = 2), updated once per substep
  std::vector<double> cl_integral;  // (N,2)    integral of the current error [A s]
  std::vector<double> cl_voltage;   // (N,2)    voltage held over the last substep [V]
  std::vector<double> cl_i_ref;     // (N,2)    last current set point V_cmd/R0 [A]
  std::vector<double> cl_i_meas;    // (N,2)    last sensed current [A]
  std::vector<std::int32_t> events; // (N)      EventBits
  std::vector<std::int32_t> active; // (N)      0 once a vehicle diverged

  // ---- instantaneous outputs at the current state
  std::vector<double> voltage, current, p_elec, motor_torque;  // (N,2)
  std::vector<double> p_aero;       // (N)
  std::vector<double> lc_force, lc_torque;  // (N,3)
  std::vector<double> wing_force;   // (N,6)

  // ---- time integrals since reset_accumulators() (RK4-weighted, consistent with the integrator)
  std::vector<double> acc_time;     // (N)
  std::vector<double> acc_lc_force, acc_lc_torque;  // (N,3)
  std::vector<double> acc_wing_force;  // (N,6)
  std::vector<double> acc_p_elec, acc_current_sq, acc_abs_theta_dot;  // (N,2)
  std::vector<double> acc_p_aero;   // (N)

 private:
  void gather(int i, double* x) const;
  void scatter(int i, const double* x);
  void step_vehicle(int i, int k, const int* at = nullptr, int n_at = 0, double* snap = nullptr);
  void write_snapshot(int i, double t, const double* x, const double cur[2], double* row) const;
  void outputs_vehicle(int i);

  int n_;
  double dt_;
  std::vector<VehicleParams> params_;
  std::vector<Drive> drive_;
};

}  // namespace fwmav
