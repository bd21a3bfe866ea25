// The programs' command lines: CLI11 behind a small interface, compiled once (command_line.cpp).
// CLI11 2.1 is header-only and costs about 25 s of CPU per translation unit at -O3 (measured on
// the 2-core machine, a program that only parses two options); behind this interface the programs
// compile it once, and their own files do not include it. Parsing, validation, help and error
// messages are CLI11's, unchanged.
#pragma once

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hlmpc/core/name_table.hpp"
#include "programs/options.hpp"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace programs {

/// One option of a CommandLine, to refine after adding it (the calls chain).
class CommandLineOption {
 public:
  CommandLineOption& required();
  /// Show the value it had when it was added as the default in --help.
  CommandLineOption& show_default();
  /// Values in [low, high].
  CommandLineOption& range(int low, int high);
  CommandLineOption& non_negative();
  CommandLineOption& positive();
  CommandLineOption& one_of(std::initializer_list<const char*> names);
  CommandLineOption& one_of(const std::vector<std::string>& names);
  /// The default shown in --help, for options stored through a function.
  CommandLineOption& default_text(const std::string& text);
  /// A check that returns an empty string for a good value, else the message.
  CommandLineOption& check(std::function<std::string(const std::string&)> validator);

 private:
  friend class CommandLine;
  explicit CommandLineOption(CLI::Option* option) : option_(option) {}
  CLI::Option* option_;
};

/// A program's command line, or one of its subcommands.
class CommandLine {
 public:
  explicit CommandLine(std::string description);
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  /// `--name` (or a positional argument without dashes) stored into `value`; T is int,
  /// std::uint64_t or std::string.
  template <class T>
  CommandLineOption add(const std::string& name, T& value, const std::string& help);
  /// `--name` handed to `store` when given; T is int, double or std::string.
  template <class T>
  CommandLineOption add_function(const std::string& name, std::function<void(const T&)> store,
                                 const std::string& help);
  void add_flag(const std::string& name, bool& value, const std::string& help);
  void add_flag(const std::string& name, std::function<void()> on_given, const std::string& help);
  void footer(const std::string& text);

  /// A subcommand, owned by this command line; exactly one must be given.
  CommandLine& add_subcommand(const std::string& name, const std::string& description);
  /// Whether this subcommand was the one given.
  [[nodiscard]] bool given() const;

  /// Parses the arguments. Returns the exit code when the program should stop here (0 after
  /// --help, non-zero after an error, both printed), or -1 to go on.
  [[nodiscard]] int parse(int argc, char** argv);

 private:
  explicit CommandLine(CLI::App* subcommand);
  std::unique_ptr<CLI::App> owned_;
  CLI::App* app_;
  std::vector<std::unique_ptr<CommandLine>> subcommands_;
};

/// `name` parsed into `value` through E's name table: the names are the option's allowed values
/// (in its check and its --help), and the value it had is shown as the default.
template <hlmpc::NamedEnum E>
CommandLineOption add_choice(CommandLine& cli, const std::string& name, E& value,
                             const std::string& help) {
  return cli
      .add_function<std::string>(
          name, [&value, name](const std::string& v) { value = hlmpc::from_string<E>(v, name); },
          help)
      .one_of(hlmpc::names_of<E>().names())
      .default_text(std::string(hlmpc::name_of(value)));
}

/// As add_choice, for a choice that "policy" leaves to the policy file (nullopt).
template <hlmpc::NamedEnum E>
CommandLineOption add_choice_or_policy(CommandLine& cli, const std::string& name,
                                       std::optional<E>& value, const std::string& help) {
  std::vector<std::string> names = hlmpc::names_of<E>().names();
  names.emplace_back(from_policy_name);
  return cli
      .add_function<std::string>(
          name, [&value, name](const std::string& v) { value = choice_or_policy<E>(v, name); },
          help)
      .one_of(names)
      .default_text(std::string(name_or_policy(value)));
}

/// As add_choice, for an override that is unset (nullopt) unless given.
template <hlmpc::NamedEnum E>
CommandLineOption add_override(CommandLine& cli, const std::string& name, std::optional<E>& value,
                               const std::string& help) {
  return cli
      .add_function<std::string>(
          name, [&value, name](const std::string& v) { value = hlmpc::from_string<E>(v, name); },
          help)
      .one_of(hlmpc::names_of<E>().names());
}

/// `--sim` and `--road`: the simulator (numeric or SUMO) and, in SUMO, the road.
void add_simulator_options(CommandLine& cli, CommonOptions& o);

/// `--scenario`: the paper's scenario or the reference implementation's.
void add_scenario_option(CommandLine& cli, CommonOptions& o);

/// `--curriculum` and `--max-iterations`.
void add_curriculum_and_iteration_options(CommandLine& cli, CommonOptions& o);

/// `--decision-period`, for the programs that run closed loops with a decision source.
void add_decision_period_option(CommandLine& cli, CommonOptions& o);

/// `--solver`, for the programs that run closed loops with either real-time solver.
void add_solver_option(CommandLine& cli, CommonOptions& o);

/// `--method`, `--policy`, `--scenario`, `--sim`, `--road`, `--curriculum`, `--max-iterations`.
void add_common_options(CommandLine& cli, CommonOptions& o);

/// --mpc (part of the common options; hlmpc-train adds it alone).
void add_mpc_option(CommandLine& cli, CommonOptions& o);

}  // namespace programs
