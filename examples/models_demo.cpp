// Steps the dynamic and kinematic bicycle through a 2 s left turn and prints both trajectories.
#include <cstdio>

#include "demo_arguments.hpp"
#include "hlmpc/models/dynamic_bicycle.hpp"
#include "hlmpc/models/kinematic_bicycle.hpp"

int main(int argc, char** argv) {
  if (const int rc = programs::demo_arguments(
          argc, argv,
          "Steps the dynamic and kinematic bicycle through a 2 s left turn; prints both as CSV.",
          "hlmpc-models-demo > turn.csv");
      rc >= 0) {
    return rc;
  }
  const hlmpc::DynamicBicycle dynamic;
  const hlmpc::KinematicBicycle kinematic;
  hlmpc::DynamicBicycle::StateVector x;
  x << 0, -2.5, 0, 8, 0, 0;
  hlmpc::KinematicBicycle::StateVector y(0, -2.5, 0, 8);
  const hlmpc::DynamicBicycle::InputVector u(0.5, 0.05);
  std::printf("t,px_dyn,py_dyn,phi_dyn,px_kin,py_kin,phi_kin\n");
  for (int k = 0; k <= 20; ++k) {
    std::printf("%.1f,%.3f,%.3f,%.4f,%.3f,%.3f,%.4f\n", 0.1 * k, x(0), x(1), x(2), y(0), y(1),
                y(2));
    x = dynamic.step(x, u, 0.1);
    y = kinematic.step(y, u, 0.1);
  }
}
