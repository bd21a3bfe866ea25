// The programs' policy files (policies.hpp) and the options that read them (options.hpp),
// compiled once.
#include "programs/policies.hpp"

#include <stdexcept>
#include <string>

#include "programs/options.hpp"

namespace programs {

hlmpc::PolicyFile read_policy_file(const std::filesystem::path& path) {
  return hlmpc::load_policy(path);
}

void write_policy_file(const std::filesystem::path& path, const hlmpc::PolicyFile& file) {
  hlmpc::save_policy(path, file);
}

void write_policy_file_without_optimiser(const std::filesystem::path& path,
                                         const hlmpc::PolicyFile& file) {
  hlmpc::save_policy_without_optimiser(path, file);
}

bool moving_goal_of(const hlmpc::PolicyFile& file) {
  const auto it = file.training.find("goal");
  if (it == file.training.end() || !it->is_string()) return false;
  return moving_goal_from_name(it->get<std::string>(), "policy training.goal");
}

hlmpc::Actuation actuation_of(const hlmpc::PolicyFile& file) {
  const auto it = file.training.find("mpc");
  if (it == file.training.end() || !it->is_string()) return hlmpc::Actuation::paper;
  return hlmpc::actuation_from_name(it->get<std::string>(), "policy training.mpc");
}

bool moving_goal_for(const CommonOptions& o) {
  if (o.goal != "policy") return moving_goal_from_name(o.goal, "--goal");
  if (o.method == Method::he) return default_moving_goal;
  return moving_goal_of(read_policy_file(policy_path(o, false)));
}

hlmpc::Actuation actuation_for(const CommonOptions& o) {
  if (o.mpc != "policy") return hlmpc::actuation_from_name(o.mpc, "--mpc");
  if (o.method == Method::he) return default_actuation;
  return actuation_of(read_policy_file(policy_path(o, false)));
}

hlmpc::Policy load_method_policy(const CommonOptions& o) {
  const std::string path = policy_path(o, true);
  hlmpc::PolicyFile file = read_policy_file(path);
  if (file.policy.layout() != layout_of(o.method)) {
    throw std::invalid_argument("--policy " + path + " has the " +
                                std::string(hlmpc::to_string(file.policy.layout())) +
                                " layout, but " + display_name(o.method) + " needs " +
                                std::string(hlmpc::to_string(layout_of(o.method))));
  }
  return std::move(file.policy);
}

}  // namespace programs
