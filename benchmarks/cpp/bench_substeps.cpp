// Instruction-count benchmark of the engine without Python (run under valgrind --tool=callgrind):
// N free-flying copies of the self-contained test vehicle (cpp/tests/test_vehicle.hpp), K substeps.
//   bench_substeps N K LANES
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "../../cpp/tests/test_vehicle.hpp"
#include "fwmav/engine.hpp"

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 64;
  const int k = argc > 2 ? std::atoi(argv[2]) : 20;
  const int lanes = argc > 3 ? std::atoi(argv[3]) : fwmav::Engine::max_lanes();
  std::vector<fwmav::VehicleParams> ps(n, test_vehicle(0));
  fwmav::Engine e(ps, 2e-4);
  e.set_lanes(lanes);
  for (int i = 0; i < n; ++i) {
    const double p0[3] = {0, 0, 1};
    e.reset_vehicle(i, p0);
    e.drive(i).vpp[0] = e.drive(i).vpp[1] = 2.0;
  }
  e.step(k, 1);
  std::printf("theta[0] = %.17g\n", e.theta[0]);
  return 0;
}
