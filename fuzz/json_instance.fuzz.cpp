// libFuzzer target: the JSON instance reader of hlmpc-solve. Any input must either give a valid
// instance or a hlmpc::invalid_argument / JSON parse error; anything else (another exception, a
// crash, a sanitizer report, a leak) is a finding.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "hlmpc/hlmpc.hpp"
#include "hlmpc/io/json_instance.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using Car = hlmpc::DynamicBicycle;
  static const hlmpc::MpcSettings<Car> settings;
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(data, data + size);
  } catch (const nlohmann::json::exception&) {  // parse errors, numbers out of range
    return 0;
  }
  const nlohmann::json items = doc.is_array() ? doc : nlohmann::json::array({doc});
  for (const auto& item : items) {
    try {
      const auto in = hlmpc::io::read_instance<Car>(item, settings, "fuzz: ");
      in.instance.validate();  // what the reader accepts, the solvers accept
    } catch (const hlmpc::invalid_argument&) {
    }
  }
  return 0;
}
