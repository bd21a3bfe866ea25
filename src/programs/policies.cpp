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

Goal goal_of(const hlmpc::PolicyFile& file) {
  const auto it = file.training.find("goal");
  if (it == file.training.end() || !it->is_string()) return Goal::fixed;
  return hlmpc::from_string<Goal>(it->get<std::string>(), "policy training.goal");
}

hlmpc::PlantKind plant_of(const hlmpc::PolicyFile& file) {
  const auto it = file.training.find("plant");
  if (it == file.training.end() || !it->is_string()) return hlmpc::PlantKind::ideal;
  return hlmpc::from_string<hlmpc::PlantKind>(it->get<std::string>(), "policy training.plant");
}

hlmpc::PlantKind plant_for(const CommonOptions& o) {
  if (o.plant) return *o.plant;
  if (o.method == Method::he) return default_plant;
  return plant_of(read_policy_file(policy_path(o, false)));
}

hlmpc::Actuation actuation_of(const hlmpc::PolicyFile& file) {
  const auto it = file.training.find("mpc");
  if (it == file.training.end() || !it->is_string()) return hlmpc::Actuation::paper;
  return hlmpc::actuation_from_name(it->get<std::string>(), "policy training.mpc");
}

Goal goal_for(const CommonOptions& o) {
  if (o.goal) return *o.goal;
  if (o.method == Method::he) return default_goal;
  return goal_of(read_policy_file(policy_path(o, false)));
}

hlmpc::Actuation actuation_for(const CommonOptions& o) {
  if (o.mpc) return *o.mpc;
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
