// Uses the installed hlmpc package: one step of the dynamic bicycle.
#include <hlmpc/hlmpc.hpp>
#include <iostream>

int main() {
  const hlmpc::DynamicBicycle car;
  hlmpc::DynamicBicycle::StateVector x;
  x << 0, -2.5, 0, 5, 0, 0;
  const auto next = car.step(x, hlmpc::DynamicBicycle::InputVector(1.0, 0.05), 0.1);
  std::cout << "hlmpc consumer: p_x after one step = " << next(0) << "\n";
  return next.allFinite() ? 0 : 1;
}
