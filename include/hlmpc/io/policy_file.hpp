/// @file
/// Policy files: a versioned JSON document holding a policy (layout, architecture,
/// normalisation, output map, parameters), its optimiser state (optional: a policy that is only
/// evaluated or shipped needs none) and its training progress, with a checksum. Written
/// atomically; loading checks every field. Format: docs/learning.md. Needs nlohmann-json.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/io/atomic_file.hpp"
#include "hlmpc/learning/adam.hpp"
#include "hlmpc/learning/policy.hpp"

namespace hlmpc {

/// Everything a policy file holds.
struct PolicyFile {
  /// The version this code writes (it reads 1 and 2 too, as policies that decide once).
  static constexpr int format_version = 3;
  Policy policy;                                       ///< the policy
  Adam optimiser;                                      ///< its optimiser state
  nlohmann::json training = nlohmann::json::object();  ///< training progress (free-form object)
  /// Whether the file holds the optimiser state. Without it (a file to evaluate or ship, a third
  /// of the size), `optimiser` is a fresh Adam with default settings.
  bool has_optimiser = true;
};

namespace detail {
inline std::string fnv1a_hex(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

template <class V>
nlohmann::json to_array(const V& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

class PolicyReader {
 public:
  explicit PolicyReader(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void fail(const std::string& field, const std::string& why) const {
    throw invalid_argument("policy file " + source_ + ": " + field + ": " + why);
  }
  const nlohmann::json& member(const nlohmann::json& obj, const char* key,
                               const std::string& path) const {
    if (!obj.is_object() || !obj.contains(key)) fail(path + key, "missing");
    return obj.at(key);
  }
  double number(const nlohmann::json& j, const std::string& field) const {
    if (!j.is_number()) fail(field, "must be a number, is " + j.dump().substr(0, 40));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(field, "must be finite");
    return v;
  }
  long integer(const nlohmann::json& j, const std::string& field) const {
    if (!j.is_number_integer()) fail(field, "must be an integer, is " + j.dump().substr(0, 40));
    return j.get<long>();
  }
  Eigen::VectorXd vector(const nlohmann::json& j, const std::string& field,
                         Eigen::Index size = -1) const {
    if (!j.is_array()) fail(field, "must be an array");
    if (size >= 0 && static_cast<Eigen::Index>(j.size()) != size) {
      fail(field, "has " + std::to_string(j.size()) + " entries, expected " + std::to_string(size));
    }
    Eigen::VectorXd v(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      v(static_cast<Eigen::Index>(i)) = number(j[i], field + "[" + std::to_string(i) + "]");
    }
    return v;
  }

 private:
  std::string source_;
};
}  // namespace detail

/// The file's text: canonical JSON (sorted keys) with a checksum over everything else.
inline std::string policy_to_text(const PolicyFile& f) {
  const Policy& p = f.policy;
  const Mlp& net = p.network();
  nlohmann::json j;
  j["format"] = "hlmpc-policy";
  j["version"] = PolicyFile::format_version;
  j["layout"] = std::string(to_string(p.layout()));
  j["architecture"] = {{"sizes", net.sizes()},
                       {"hidden_activation", "leaky_relu"},
                       {"leaky_slope", net.leaky_slope()},
                       {"output_activation", "linear"}};
  j["normalisation"] = {{"mean", detail::to_array(p.normalisation().mean)},
                        {"scale", detail::to_array(p.normalisation().scale)}};
  const OutputMap& map = p.output_map();
  j["output_map"] = {
      {"offset", detail::to_array(map.offset)},
      {"scale", detail::to_array(map.scale)},
      {"anchor", map.anchor},
      {"exponential", map.exponential},
      {"countdown",
       map.countdown.empty() ? std::vector<bool>(map.offset.size(), false) : map.countdown}};
  const DecisionSchedule& schedule = p.schedule();
  j["decision"] = {
      {"period", schedule.redecides() ? nlohmann::json(schedule.period) : nlohmann::json("once")},
      {"observation_frame", std::string(to_string(schedule.frame))}};
  j["parameters"] = detail::to_array(net.parameters());
  if (f.has_optimiser) {
    const AdamSettings& a = f.optimiser.settings;
    j["optimiser"] = {{"name", "adam"},
                      {"learning_rate", a.learning_rate},
                      {"beta1", a.beta1},
                      {"beta2", a.beta2},
                      {"epsilon", a.epsilon},
                      {"decay", a.decay},
                      {"decay_every", a.decay_every},
                      {"clip_norm", a.clip_norm},
                      {"steps", f.optimiser.steps},
                      {"m", detail::to_array(f.optimiser.m)},
                      {"v", detail::to_array(f.optimiser.v)}};
  }
  j["training"] = f.training;
  const std::string body = j.dump();
  j["checksum"] = detail::fnv1a_hex(body);
  return j.dump() + "\n";
}

/// Parses a policy file's text; `source` names it in messages. Throws hlmpc::invalid_argument
/// naming the field and the problem for anything missing, malformed, inconsistent or corrupted.
inline PolicyFile parse_policy(std::string_view text, const std::string& source = "<text>") {
  detail::PolicyReader r(source);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    r.fail("JSON", e.what());
  }
  if (!j.is_object()) r.fail("document", "must be a JSON object");
  const auto& format = r.member(j, "format", "");
  if (format != "hlmpc-policy") r.fail("format", "must be \"hlmpc-policy\"");
  const long version = r.integer(r.member(j, "version", ""), "version");
  if (version < 1 || version > PolicyFile::format_version) {
    r.fail("version", std::to_string(version) + " is not supported (this build reads 1 to " +
                          std::to_string(PolicyFile::format_version) + ")");
  }
  const auto& checksum = r.member(j, "checksum", "");
  if (!checksum.is_string()) r.fail("checksum", "must be a string");
  nlohmann::json body = j;
  body.erase("checksum");
  if (detail::fnv1a_hex(body.dump()) != checksum.get<std::string>()) {
    r.fail("checksum", "does not match the content (the file is corrupted or was edited)");
  }
  const auto& layout_name = r.member(j, "layout", "");
  LayoutKind layout;
  if (layout_name == "augmented") {
    layout = LayoutKind::augmented;
  } else if (layout_name == "se3") {
    layout = LayoutKind::se3;
  } else {
    r.fail("layout", "must be \"augmented\" or \"se3\", is " + layout_name.dump());
  }
  const auto& arch = r.member(j, "architecture", "");
  const auto& sizes_json = r.member(arch, "sizes", "architecture.");
  if (!sizes_json.is_array() || sizes_json.size() < 2) {
    r.fail("architecture.sizes", "must be an array of at least 2 layer sizes");
  }
  std::vector<int> sizes;
  for (std::size_t i = 0; i < sizes_json.size(); ++i) {
    const long s = r.integer(sizes_json[i], "architecture.sizes[" + std::to_string(i) + "]");
    if (s < 1 || s > 100000) {
      r.fail("architecture.sizes[" + std::to_string(i) + "]", "must be in [1, 100000]");
    }
    sizes.push_back(static_cast<int>(s));
  }
  if (r.member(arch, "hidden_activation", "architecture.") != "leaky_relu" ||
      r.member(arch, "output_activation", "architecture.") != "linear") {
    r.fail("architecture", "only leaky_relu hidden layers and a linear output are supported");
  }
  const double slope =
      r.number(r.member(arch, "leaky_slope", "architecture."), "architecture.leaky_slope");
  try {
    Mlp net(sizes, slope);
    const auto& norm = r.member(j, "normalisation", "");
    Normalisation n;
    n.mean = r.vector(r.member(norm, "mean", "normalisation."), "normalisation.mean", 10);
    n.scale = r.vector(r.member(norm, "scale", "normalisation."), "normalisation.scale", 10);
    const int nz = decision_size(layout);
    const auto& map = r.member(j, "output_map", "");
    OutputMap m;
    m.offset = r.vector(r.member(map, "offset", "output_map."), "output_map.offset", nz);
    m.scale = r.vector(r.member(map, "scale", "output_map."), "output_map.scale", nz);
    m.anchor.assign(nz, -1);
    m.exponential.assign(nz, false);
    if (version >= 2) {  // version 1 maps are affine
      const auto& anchor = r.member(map, "anchor", "output_map.");
      const auto& exponential = r.member(map, "exponential", "output_map.");
      if (!anchor.is_array() || static_cast<int>(anchor.size()) != nz) {
        r.fail("output_map.anchor", "must be an array of " + std::to_string(nz) + " integers");
      }
      if (!exponential.is_array() || static_cast<int>(exponential.size()) != nz) {
        r.fail("output_map.exponential", "must be an array of " + std::to_string(nz) + " booleans");
      }
      for (int i = 0; i < nz; ++i) {
        const std::string index = std::to_string(i);
        const long a = r.integer(anchor[i], "output_map.anchor[" + index + "]");
        if (a < -1 || a >= Observation::RowsAtCompileTime) {
          r.fail("output_map.anchor[" + index + "]",
                 std::to_string(a) + " is not -1 or an observation feature (0-9)");
        }
        m.anchor[i] = static_cast<int>(a);
        if (!exponential[i].is_boolean()) {
          r.fail("output_map.exponential[" + index + "]", "must be a boolean");
        }
        m.exponential[i] = exponential[i].get<bool>();
      }
    }
    if (version >= 3) {  // earlier maps subtract no time
      const auto& countdown = r.member(map, "countdown", "output_map.");
      if (!countdown.is_array() || static_cast<int>(countdown.size()) != nz) {
        r.fail("output_map.countdown", "must be an array of " + std::to_string(nz) + " booleans");
      }
      m.countdown.assign(nz, false);
      for (int i = 0; i < nz; ++i) {
        if (!countdown[i].is_boolean()) {
          r.fail("output_map.countdown[" + std::to_string(i) + "]", "must be a boolean");
        }
        m.countdown[i] = countdown[i].get<bool>();
      }
    }
    net.set_parameters(
        r.vector(r.member(j, "parameters", ""), "parameters", net.parameters().size()));
    Policy policy(layout, std::move(net), n, m);
    if (version >= 3) {  // versions 1 and 2 decide once, in the absolute frame
      const auto& decision = r.member(j, "decision", "");
      const auto& period = r.member(decision, "period", "decision.");
      const auto& frame = r.member(decision, "observation_frame", "decision.");
      DecisionSchedule schedule;
      if (period != "once") {
        schedule.period = r.number(period, "decision.period");
        if (schedule.period <= 0) r.fail("decision.period", "must be positive or \"once\"");
      }
      if (frame == "ego") {
        schedule.frame = ObservationFrame::ego;
      } else if (frame != "absolute") {
        r.fail("decision.observation_frame", "must be \"absolute\" or \"ego\", is " + frame.dump());
      }
      policy.set_schedule(schedule);
    }
    const Eigen::Index np = policy.network().parameters().size();
    Adam adam(np, AdamSettings{});
    const bool has_optimiser = j.contains("optimiser");
    if (has_optimiser) {
      const auto& opt = j.at("optimiser");
      if (r.member(opt, "name", "optimiser.") != "adam")
        r.fail("optimiser.name", "must be \"adam\"");
      AdamSettings as;
      as.learning_rate =
          r.number(r.member(opt, "learning_rate", "optimiser."), "optimiser.learning_rate");
      as.beta1 = r.number(r.member(opt, "beta1", "optimiser."), "optimiser.beta1");
      as.beta2 = r.number(r.member(opt, "beta2", "optimiser."), "optimiser.beta2");
      as.epsilon = r.number(r.member(opt, "epsilon", "optimiser."), "optimiser.epsilon");
      as.decay = r.number(r.member(opt, "decay", "optimiser."), "optimiser.decay");
      as.decay_every = static_cast<int>(
          r.integer(r.member(opt, "decay_every", "optimiser."), "optimiser.decay_every"));
      as.clip_norm = r.number(r.member(opt, "clip_norm", "optimiser."), "optimiser.clip_norm");
      adam = Adam(np, as);
      adam.steps = r.integer(r.member(opt, "steps", "optimiser."), "optimiser.steps");
      if (adam.steps < 0) r.fail("optimiser.steps", "must be non-negative");
      adam.m = r.vector(r.member(opt, "m", "optimiser."), "optimiser.m", np);
      adam.v = r.vector(r.member(opt, "v", "optimiser."), "optimiser.v", np);
      if ((adam.v.array() < 0).any()) r.fail("optimiser.v", "must be non-negative");
    }
    const auto& training = r.member(j, "training", "");
    if (!training.is_object()) r.fail("training", "must be an object");
    return PolicyFile{std::move(policy), std::move(adam), training, has_optimiser};
  } catch (const invalid_argument& e) {
    const std::string what = e.what();
    if (what.rfind("policy file ", 0) == 0) throw;
    r.fail("content", what);
  }
}

/// Writes a policy file atomically (temporary file, fsync, rename).
inline void save_policy(const std::filesystem::path& path, const PolicyFile& f) {
  write_file_atomically(path, policy_to_text(f));
}

/// Reads and checks a policy file; throws hlmpc::invalid_argument (bad content) or
/// std::runtime_error (a path that is missing, a directory, unreadable or empty), naming the file.
inline PolicyFile load_policy(const std::filesystem::path& path) {
  const std::string name = "policy file " + path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw std::runtime_error(name + " is a directory");
  if (!std::filesystem::exists(path, ec)) throw std::runtime_error(name + " does not exist");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + name + " (permission denied?)");
  std::stringstream text;
  text << in.rdbuf();
  if (text.str().empty()) throw std::runtime_error(name + " is empty");
  return parse_policy(text.str(), path.string());
}

/// Writes the policy alone, without its optimiser state: a third of the size, for a policy that
/// is evaluated or shipped rather than trained further.
inline void save_policy_without_optimiser(const std::filesystem::path& path, PolicyFile f) {
  f.has_optimiser = false;
  save_policy(path, f);
}

}  // namespace hlmpc
