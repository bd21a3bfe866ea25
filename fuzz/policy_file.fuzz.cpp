// libFuzzer target: the policy-file loader. Any input must either load or be rejected with
// hlmpc::invalid_argument; anything else is a finding.
#include <cstdint>
#include <string_view>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/io/policy_file.hpp"

namespace {
void load(std::string_view text) {
  try {
    const hlmpc::PolicyFile f = hlmpc::parse_policy(text, "fuzz");
    hlmpc::Observation o = hlmpc::Observation::Zero();
    const Eigen::VectorXd z = f.policy.decide(o);  // a loaded policy must be usable
    if (z.size() != hlmpc::decision_size(f.policy.layout())) __builtin_trap();
  } catch (const hlmpc::invalid_argument&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  load(text);
  // Mutations nearly always break the checksum; to reach the field checks behind it, load the
  // same document again with its checksum recomputed.
  try {
    nlohmann::json j = nlohmann::json::parse(text);
    if (j.is_object()) {
      j.erase("checksum");
      j["checksum"] = hlmpc::detail::fnv1a_hex(j.dump());
      load(j.dump());
    }
  } catch (const nlohmann::json::exception&) {
  }
  return 0;
}
