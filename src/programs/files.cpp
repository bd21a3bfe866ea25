// The file handling of the hlmpc programs (files.hpp), compiled once.
#include "programs/files.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

extern char** environ;

namespace programs {

namespace fs = std::filesystem;

void require_writable_directory(const fs::path& dir, const std::string& option) {
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw std::invalid_argument(option + " " + dir.string() + ": the directory is not writable");
  }
}

void prepare_output_file(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    throw std::invalid_argument(option + " " + path + " is a directory (give a file name)");
  }
  const fs::path parent = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  fs::create_directories(parent, ec);
  if (!fs::is_directory(parent)) {
    throw std::invalid_argument(option + " " + path + ": cannot create the directory " +
                                parent.string() + (ec ? " (" + ec.message() + ")" : ""));
  }
  require_writable_directory(parent, option);
}

void prepare_output_directory(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  const fs::path p(path);
  std::error_code ec;
  if (fs::exists(p, ec) && !fs::is_directory(p, ec)) {
    throw std::invalid_argument(option + " " + path + " is a file, not a directory");
  }
  fs::create_directories(p, ec);
  if (!fs::is_directory(p)) {
    throw std::invalid_argument(option + " " + path + ": cannot create the directory" +
                                (ec ? " (" + ec.message() + ")" : ""));
  }
  require_writable_directory(p, option);
}

void check_input_file(const std::string& path, const std::string& option) {
  const fs::path p(path);
  std::error_code ec;
  if (!fs::exists(p, ec)) throw std::invalid_argument(option + " " + path + " does not exist");
  if (fs::is_directory(p, ec)) throw std::invalid_argument(option + " " + path + " is a directory");
  if (::access(p.c_str(), R_OK) != 0) {
    throw std::invalid_argument(option + " " + path + " is not readable (permission denied)");
  }
  if (fs::is_regular_file(p, ec) && fs::file_size(p, ec) == 0) {
    throw std::invalid_argument(option + " " + path + " is empty");
  }
}

fs::path& data_directory_override() {
  static fs::path where;  // set by an embedding (the Python module) that knows better
  return where;
}

fs::path data_directory() {
  if (!data_directory_override().empty()) return data_directory_override();
  if (const char* env = std::getenv("HLMPC_DATA_DIR"); env && *env) return fs::path(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return fs::path("share/hlmpc");
  return exe.parent_path().parent_path() / "share" / "hlmpc";
}

fs::path shipped_policy(const std::string& method) {
  const fs::path p = data_directory() / "policies" / (method + ".json");
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    throw std::invalid_argument("--method " + method +
                                " needs --policy FILE: no shipped policy at " + p.string() +
                                " (train one with hlmpc-train)");
  }
  return p;
}

namespace {
// Runs argv (argv[0] looked up on PATH) and returns its exit status, -1 if it could not start.
// Its standard output goes to our standard error: a program's standard output is its result.
int run_program(const std::vector<std::string>& args, bool quiet) {
  std::fflush(stdout);
  std::fflush(stderr);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  } else {
    posix_spawn_file_actions_adddup2(&actions, 2, 1);
  }
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  if (::waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
}  // namespace

std::string plotting_python() {
  for (const std::string candidate : {"/usr/bin/python3", "python3"}) {
    if (run_program({candidate, "-c", "import matplotlib"}, true) == 0) return candidate;
  }
  return {};
}

bool run_plot_script(const std::string& script, const std::vector<std::string>& args) {
  const std::string python = plotting_python();
  if (python.empty()) {
    std::fprintf(stderr,
                 "--plot: no Python with matplotlib (tried /usr/bin/python3 and python3 on "
                 "PATH); install it with: sudo apt-get install python3-matplotlib\n");
    return false;
  }
  const fs::path path = data_directory() / "scripts" / script;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    std::fprintf(stderr, "--plot: the plotting script %s is missing\n", path.c_str());
    return false;
  }
  std::vector<std::string> command{python, path.string()};
  command.insert(command.end(), args.begin(), args.end());
  if (run_program(command, false) != 0) {
    std::fprintf(stderr, "--plot: %s %s failed\n", python.c_str(), path.c_str());
    return false;
  }
  return true;
}

}  // namespace programs
