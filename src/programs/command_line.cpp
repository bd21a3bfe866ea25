// The programs' command lines (command_line.hpp): the one translation unit that compiles CLI11.
#include "programs/command_line.hpp"

#include <CLI/CLI.hpp>
#include <exception>
#include <vector>

namespace programs {

CommandLineOption& CommandLineOption::required() {
  option_->required();
  return *this;
}

CommandLineOption& CommandLineOption::show_default() {
  option_->capture_default_str();
  return *this;
}

CommandLineOption& CommandLineOption::range(int low, int high) {
  option_->check(CLI::Range(low, high));
  return *this;
}

CommandLineOption& CommandLineOption::non_negative() {
  option_->check(CLI::NonNegativeNumber);
  return *this;
}

CommandLineOption& CommandLineOption::positive() {
  option_->check(CLI::PositiveNumber);
  return *this;
}

CommandLineOption& CommandLineOption::one_of(std::initializer_list<const char*> names) {
  option_->check(CLI::IsMember(std::vector<const char*>(names)));
  return *this;
}

CommandLineOption& CommandLineOption::one_of(const std::vector<std::string>& names) {
  option_->check(CLI::IsMember(names));
  return *this;
}

CommandLineOption& CommandLineOption::default_text(const std::string& text) {
  option_->default_str(text);
  return *this;
}

CommandLineOption& CommandLineOption::check(
    std::function<std::string(const std::string&)> validator) {
  option_->check(std::move(validator));
  return *this;
}

CommandLine::CommandLine(std::string description)
    : owned_(std::make_unique<CLI::App>(std::move(description))), app_(owned_.get()) {}

CommandLine::CommandLine(CLI::App* subcommand) : app_(subcommand) {}

CommandLine::~CommandLine() = default;

template <class T>
CommandLineOption CommandLine::add(const std::string& name, T& value, const std::string& help) {
  return CommandLineOption(app_->add_option(name, value, help));
}

template CommandLineOption CommandLine::add(const std::string&, int&, const std::string&);
template CommandLineOption CommandLine::add(const std::string&, std::uint64_t&, const std::string&);
template CommandLineOption CommandLine::add(const std::string&, std::string&, const std::string&);

template <class T>
CommandLineOption CommandLine::add_function(const std::string& name,
                                            std::function<void(const T&)> store,
                                            const std::string& help) {
  return CommandLineOption(app_->add_option_function<T>(name, std::move(store), help));
}

template CommandLineOption CommandLine::add_function(const std::string&,
                                                     std::function<void(const int&)>,
                                                     const std::string&);
template CommandLineOption CommandLine::add_function(const std::string&,
                                                     std::function<void(const double&)>,
                                                     const std::string&);
template CommandLineOption CommandLine::add_function(const std::string&,
                                                     std::function<void(const std::string&)>,
                                                     const std::string&);

void CommandLine::add_flag(const std::string& name, bool& value, const std::string& help) {
  app_->add_flag(name, value, help);
}

void CommandLine::add_flag(const std::string& name, std::function<void()> on_given,
                           const std::string& help) {
  app_->add_flag_callback(name, std::move(on_given), help);
}

void CommandLine::footer(const std::string& text) {
  app_->footer(text);
}

CommandLine& CommandLine::add_subcommand(const std::string& name, const std::string& description) {
  app_->require_subcommand(1);
  subcommands_.push_back(
      std::unique_ptr<CommandLine>(new CommandLine(app_->add_subcommand(name, description))));
  return *subcommands_.back();
}

bool CommandLine::given() const {
  return app_->parsed();
}

int CommandLine::parse(int argc, char** argv) {
  try {
    app_->parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app_->exit(e);
  }
  return -1;
}

void add_simulator_options(CommandLine& cli, CommonOptions& o) {
  add_choice(cli, "--sim", o.sim,
             "numeric (hlmpc's own traffic) or sumo (co-simulation with SUMO; trials run one "
             "at a time)");
  add_choice(cli, "--road", o.road,
             "with --sim sumo: straight or ring (a curved ring-road section)");
}

void add_scenario_option(CommandLine& cli, CommonOptions& o) {
  add_choice(cli, "--scenario", o.scenario, "paper (spec §4) or reference (spec §4b)");
  add_choice(cli, "--traffic", o.traffic,
             "the target lane's traffic: paper (spec §4: it holds its speed whatever the ego "
             "does) or reactive (drivers who follow their leaders and react to the ego: yield, "
             "ignore it or close the gap; docs/traffic.md)");
  add_choice(cli, "--drivers", o.drivers,
             "with --traffic reactive: the default mix of driver types, or one type alone "
             "(yielding, ignoring, closing)");
}

void add_curriculum_and_iteration_options(CommandLine& cli, CommonOptions& o) {
  cli.add("--curriculum", o.curriculum, "scenario setting 1, 2 or 3").range(1, 3).show_default();
  cli.add("--max-iterations", o.max_iterations, "MPC iteration cap per solve")
      .range(1, 100000)
      .show_default();
}

void add_decision_period_option(CommandLine& cli, CommonOptions& o) {
  cli.add_function<std::string>(
         "--decision-period",
         [&o](const std::string& v) {
           o.decision_period = decision_period_or_policy(v, "--decision-period");
         },
         "seconds between decisions of z, once (the paper: z held from t = 0), or policy "
         "(the period the policy was trained with; once for mpc-he)")
      .check([](const std::string& v) {
        try {
          decision_period_or_policy(v, "--decision-period");
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
        return std::string();
      })
      .default_text(std::string(from_policy_name));
}

void add_solver_option(CommandLine& cli, CommonOptions& o) {
  add_choice(cli, "--solver", o.solver,
             "MPC solver: active-set (the default, docs/mpc.md) or structured (interior point)");
}

void add_common_options(CommandLine& cli, CommonOptions& o) {
  add_choice(cli, "--method", o.method, "mpc-he, mpc-crl, mpc-rl or mpc-se3-crl")
      .required()
      .default_text("");
  cli.add("--policy", o.policy,
          "a learned method's policy file (default: the shipped policy, "
          "share/hlmpc/policies/METHOD.json)");
  add_scenario_option(cli, o);
  add_simulator_options(cli, o);
  add_curriculum_and_iteration_options(cli, o);
  add_mpc_option(cli, o);
}

void add_mpc_option(CommandLine& cli, CommonOptions& o) {
  add_choice_or_policy(cli, "--mpc", o.mpc,
                       "the MPC's actuation: paper (input bounds only), rate-limited (a passenger "
                       "car's jerk and steering-rate bounds too, and a steering-rate weight, "
                       "docs/mpc.md), or policy (the one the policy was trained with; " +
                           std::string(hlmpc::to_string(default_actuation)) + " for mpc-he)");
  add_choice_or_policy(cli, "--plant", o.plant,
                       "the car that executes the MPC's commands: ideal (the paper's: every "
                       "command at once, linear tyres), passenger-car (actuator dead times, lags "
                       "and rate limits, tyres that saturate at mu = 0.9; docs/plant.md), or "
                       "policy (the one the policy was trained in; " +
                           std::string(hlmpc::name_of(default_plant)) + " for mpc-he)");
  add_choice_or_policy(cli, "--goal", o.goal,
                       "the MPC's goal over the horizon: static (the paper: the gap's centre now, "
                       "at every stage), moving (moving on at the gap's current speed, "
                       "docs/mpc.md), or policy (the one the policy was trained with; " +
                           std::string(hlmpc::name_of(default_goal)) +
                           " for mpc-he and hlmpc-search; hlmpc-train: the preset's, moving for "
                           "hlmpc, static for paper)");
}

}  // namespace programs
