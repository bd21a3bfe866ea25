/// @file
/// libsumo runs one simulation per process: this is the process's one SUMO session, which owns
/// the generated networks and says which scenario the running simulation belongs to.
#pragma once

#include <libsumo/libsumo.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "hlmpc/sumo/sumo_network.hpp"

namespace hlmpc::detail {

class SumoSession {
 public:
  static SumoSession& instance() {
    static SumoSession session;
    return session;
  }

  SumoSession(const SumoSession&) = delete;
  SumoSession& operator=(const SumoSession&) = delete;

  /// The network for `settings`, built on first use (once per process and settings).
  const SumoNetwork& network(const SumoNetworkSettings& settings) {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& n : networks_) {
      if (n->settings() == settings) return *n;
    }
    const auto dir = directory() / ("net" + std::to_string(networks_.size()));
    networks_.push_back(std::make_unique<SumoNetwork>(settings, dir));
    return *networks_.back();
  }

  /// A scratch directory of this process, removed at exit (HLMPC_SUMO_KEEP=1 keeps it).
  const std::filesystem::path& directory() {
    const std::lock_guard<std::mutex> lock(directory_mutex_);
    if (directory_.empty()) {
      std::string pattern = (std::filesystem::temp_directory_path() / "hlmpc-sumo-XXXXXX").string();
      if (::mkdtemp(pattern.data()) == nullptr) {
        throw std::system_error(errno, std::generic_category(), "mkdtemp " + pattern);
      }
      directory_ = pattern;
    }
    return directory_;
  }

  /// Makes `owner` the simulation's owner; throws std::logic_error while another owns it.
  void acquire(const void* owner) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (owner_ != nullptr && owner_ != owner) {
      throw std::logic_error(
          "libsumo runs one simulation per process, and another SUMO scenario is still running "
          "in this one: run SUMO trials one at a time (--threads 1), or in separate processes");
    }
    owner_ = owner;
  }

  /// Gives the simulation up (the next owner's load replaces it).
  void release(const void* owner) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (owner_ == owner) owner_ = nullptr;
  }

 private:
  SumoSession() = default;
  ~SumoSession() {
    const char* keep = std::getenv("HLMPC_SUMO_KEEP");
    if (!directory_.empty() && (keep == nullptr || std::string(keep) != "1")) {
      std::error_code ignored;
      std::filesystem::remove_all(directory_, ignored);
    }
  }

  std::vector<std::unique_ptr<SumoNetwork>> networks_;
  std::filesystem::path directory_;
  const void* owner_ = nullptr;
  // Scenarios may be constructed from several threads (an evaluation with threads > 1): the
  // session's state is guarded, and the second one to step gets the logic_error.
  mutable std::mutex mutex_;
  std::mutex directory_mutex_;
};

}  // namespace hlmpc::detail
