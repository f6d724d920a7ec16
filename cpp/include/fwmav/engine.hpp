// Batched engine: N vehicles, state stored as structure-of-arrays, RK4 substeps, threads across
// vehicles. No Python in here: the bindings in cpp/bindings expose the buffers to numpy.
#pragma once
#include <cstdint>
#include <vector>

#include "fwmav/dynamics.hpp"
#include "fwmav/fields.hpp"
#include "fwmav/params.hpp"

namespace fwmav {

class Engine {
 public:
  Engine(std::vector<VehicleParams> params, double dt);

  int size() const { return n_; }
  double dt() const { return dt_; }
  void set_dt(double dt);
  // Vehicles integrated together in SIMD lanes (a lane group): 1 or max_lanes(). Trajectories do
  // not depend on it (cpp/include/fwmav/pack.hpp); it is a speed setting.
  int lanes() const { return lanes_; }
  void set_lanes(int lanes);
  static int max_lanes();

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

  // ---- per-vehicle buffers, structure-of-arrays over vehicles (row i = vehicle i, width columns),
  // one per row of the tables in fields.hpp:
  // the continuous state, one buffer per slot (FWMAV_STATE_SLOTS: pos (N,3), quat (N,4), ...)
#define FWMAV_X(offset, name, width, unit, doc) std::vector<double> name;
  FWMAV_STATE_SLOTS(FWMAV_X)
#undef FWMAV_X
  // time, stroke reversals, discrete current-loop state (FWMAV_ENGINE_BUFFERS)
  // instantaneous outputs at the current state (FWMAV_OUTPUT_BUFFERS)
  // time integrals since reset_accumulators(), RK4-weighted (FWMAV_ACCUMULATOR_BUFFERS)
#define FWMAV_X(name, width, unit, doc) std::vector<double> name;
  FWMAV_ENGINE_BUFFERS(FWMAV_X)
  FWMAV_OUTPUT_BUFFERS(FWMAV_X)
  FWMAV_ACCUMULATOR_BUFFERS(FWMAV_X)
#undef FWMAV_X
  std::vector<std::int32_t> events; // (N)      EventBits
  std::vector<std::int32_t> active; // (N)      0 once a vehicle diverged

 private:
  void gather(int i, double* x) const;
  void scatter(int i, const double* x);
  // Advances the lane group of vehicles first .. first+W-1 (fewer at the end of the swarm).
  template <int W>
  void step_group(int first, int k, const int* at, int n_at, double* snap);
  void step_all(int k, const int* at, int n_at, double* snap, int n_threads);
  void write_snapshot(int i, double t, const double* x, const double cur[2], double* row) const;
  void outputs_vehicle(int i);

  int n_;
  double dt_;
  int lanes_;
  std::vector<VehicleParams> params_;
  std::vector<Drive> drive_;
};

}  // namespace fwmav
