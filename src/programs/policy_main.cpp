// hlmpc-policy: looks at and exports policy files. `info FILE` prints what a policy is and how it
// was trained; `export IN OUT` writes IN's policy without its optimiser state (a third of the
// size: the form in which policies are shipped, policies/*.json).

#include <iostream>

#include "programs/command_line.hpp"
#include "programs/files.hpp"
#include "programs/mains.hpp"
#include "programs/policies.hpp"

namespace programs::policy_program {

void print_info(const std::string& path, const hlmpc::PolicyFile& f) {
  const auto& net = f.policy.network();
  std::string sizes;
  for (int s : net.sizes()) {
    if (!sizes.empty()) sizes += '-';
    sizes += std::to_string(s);
  }
  std::printf("%s\n  layout %s, network %s (%ld parameters)\n", path.c_str(),
              std::string(hlmpc::to_string(f.policy.layout())).c_str(), sizes.c_str(),
              static_cast<long>(net.parameters().size()));
  if (f.has_optimiser) {
    std::printf("  optimiser state: Adam after %ld steps (training can continue)\n",
                static_cast<long>(f.optimiser.steps));
  } else {
    std::printf("  optimiser state: none (evaluation only; training restarts the optimiser)\n");
  }
  std::printf("  training: %s\n", f.training.dump().c_str());
}

}  // namespace programs::policy_program

int programs::policy_main(int argc, char** argv) {
  using namespace policy_program;
  programs::CommandLine cli{"Inspect or export hlmpc policy files."};
  std::string info_path, in_path, out_path;
  auto& info = cli.add_subcommand("info", "print a policy file's layout, network and training");
  info.add("file", info_path, "policy file").required();
  auto& exporter =
      cli.add_subcommand("export", "write a policy without its optimiser state (to ship it)");
  exporter.add("input", in_path, "policy file, e.g. a training run's DIR/policy.json").required();
  exporter.add("output", out_path, "file to write (atomically)").required();
  cli.footer("Example: hlmpc-policy export runs/crl/policy.json policies/mpc-crl.json\n");
  if (const int exit_code = cli.parse(argc, argv); exit_code >= 0) return exit_code;
  try {
    if (info.given()) {
      programs::check_input_file(info_path, "file");
      print_info(info_path, programs::read_policy_file(info_path));
      return 0;
    }
    programs::check_input_file(in_path, "input");
    programs::prepare_output_file(out_path, "output");
    programs::write_policy_file_without_optimiser(out_path, programs::read_policy_file(in_path));
    std::printf("wrote %s\n", out_path.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "hlmpc-policy: " << e.what() << "\n";
    return 2;
  }
}
