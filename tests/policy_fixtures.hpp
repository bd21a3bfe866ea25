// Small policies shared by the learning tests and the threaded determinism tests.
#pragma once

#include <cstdint>

#include "hlmpc/hlmpc.hpp"

namespace hlmpc_test {

// A 16x16 network on the paper scenario's observation, deciding once per episode.
inline hlmpc::Policy small_policy(hlmpc::LayoutKind layout, std::uint64_t seed) {
  const hlmpc::Normalisation n = hlmpc::Normalisation::of<hlmpc::LaneChangeScenario>(
      hlmpc::LaneChangeSettings::curriculum(3), 200);
  return hlmpc::Policy::create(layout, n, seed, {16, 16});
}

// A 16x16 network that re-decides every `period` seconds, observing in the ego frame.
inline hlmpc::Policy reactive_policy(double period, std::uint64_t seed) {
  const auto settings = hlmpc::LaneChangeSettings::curriculum(3);
  const auto n = hlmpc::Normalisation::of<hlmpc::LaneChangeScenario>(settings, 200,
                                                                     hlmpc::ObservationFrame::ego);
  hlmpc::Policy p = hlmpc::Policy::create(
      hlmpc::LayoutKind::augmented, n, seed,
      hlmpc::OutputMap::reactive(hlmpc::LayoutKind::augmented, settings.ego_lane_y), {16, 16});
  p.set_schedule(hlmpc::DecisionSchedule::every(period));
  return p;
}

}  // namespace hlmpc_test
