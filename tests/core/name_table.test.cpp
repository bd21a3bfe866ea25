#include <doctest/doctest.h>

#include <string>

#include "hlmpc/hlmpc.hpp"
#include "programs/run_config.hpp"
#include "test_messages.hpp"

namespace name_table_tests {

// Every name of every table parses back to its value, and names are unique.
template <hlmpc::NamedEnum E>
void check_round_trip() {
  const auto table = hlmpc::names_of<E>();
  for (const auto& [value, name] : table.entries) {
    CHECK(hlmpc::name_of(value) == name);
    CHECK(hlmpc::from_string<E>(name, "field") == value);
  }
  const auto names = table.names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) CHECK(names[i] != names[j]);
  }
}

using hlmpc_tests::message_of;

TEST_CASE("name tables: every choice's names round-trip") {
  check_round_trip<hlmpc::Actuation>();
  check_round_trip<hlmpc::LayoutKind>();
  check_round_trip<hlmpc::PlantKind>();
  check_round_trip<hlmpc::GradientEstimator>();
  check_round_trip<hlmpc::PerturbationSpace>();
  check_round_trip<hlmpc::RedecisionEstimator>();
  check_round_trip<programs::Method>();
  check_round_trip<programs::ScenarioKind>();
  check_round_trip<programs::Simulator>();
  check_round_trip<programs::Road>();
  check_round_trip<programs::SolverKind>();
  check_round_trip<programs::Goal>();
  check_round_trip<programs::LearnerPresetName>();
  check_round_trip<programs::OutputMapKind>();
  check_round_trip<programs::SpeedReference>();
  check_round_trip<programs::Switch>();
}

TEST_CASE("name tables: a bad name is refused with the field, the value and the allowed names") {
  CHECK(message_of([] { hlmpc::from_string<programs::Road>("rings", "--road"); }) ==
        "--road = \"rings\": expected straight or ring");
  CHECK(message_of([] { hlmpc::from_string<programs::Method>("mpc", "method"); }) ==
        "method = \"mpc\": expected mpc-he, mpc-crl, mpc-rl or mpc-se3-crl");
  CHECK(message_of([] { programs::choice_or_policy<programs::Goal>("still", "--goal"); }) ==
        "--goal = \"still\": expected static, moving or policy");
  CHECK(message_of([] { hlmpc::actuation_from_name("rate_limited", "mpc"); }) ==
        "mpc = \"rate_limited\": expected paper or rate-limited");
}

TEST_CASE("run configuration: 'policy' leaves a choice to the policy file") {
  CHECK_FALSE(programs::choice_or_policy<hlmpc::Actuation>("policy", "--mpc").has_value());
  CHECK(programs::choice_or_policy<hlmpc::Actuation>("rate-limited", "--mpc") ==
        hlmpc::Actuation::rate_limited);
  CHECK(programs::name_or_policy(std::optional<programs::Goal>{}) == "policy");
  CHECK(programs::name_or_policy(std::optional<programs::Goal>{programs::Goal::fixed}) == "static");
  CHECK_FALSE(programs::decision_period_or_policy("policy", "p").has_value());
  CHECK_FALSE(programs::DecisionPeriod::parse("once", "p").redecides());
  CHECK(programs::DecisionPeriod::parse("0.5", "p").seconds == 0.5);
  for (const char* bad : {"0", "-1", "nan", "inf", "1s", ""}) {
    CAPTURE(bad);
    CHECK(message_of([&] {
            programs::DecisionPeriod::parse(bad, "--decision-period");
          }).find("--decision-period") == 0);
  }
}

}  // namespace name_table_tests
