#include "emff/reproduction/renderer.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "emff/io/output_error.hpp"
#include "emff/sim/cancellation.hpp"

extern char** environ;

namespace emff::reproduction {

namespace fs = std::filesystem;

Renderer find_renderer(const fs::path& python) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw io::OutputError(fmt::format("cannot find the running executable (/proc/self/exe): {}", ec.message()));
  const fs::path package_dir = exe.parent_path().parent_path() / "share" / "emff" / "python";
  if (!fs::is_regular_file(package_dir / "emff_report" / "__init__.py", ec)) {
    throw io::OutputError(
        fmt::format("the report renderer is not installed: {} holds no emff_report package (build "
                    "the project, or install it; or run with --no-render)",
                    package_dir.string()));
  }
  if (::access(python.c_str(), X_OK) != 0) {
    throw io::OutputError(
        fmt::format("the Python interpreter {} is not executable ({}); install Debian's python3 "
                    "with python3-numpy, python3-matplotlib and python3-jsonschema (scripts/setup)",
                    python.string(), std::strerror(errno)));
  }
  return {python, package_dir};
}

namespace {

/// Runs `python -I -c <bootstrap> package_dir module args...` from an argv array and waits for it.
void run_module(const Renderer& renderer, const char* module, const std::vector<std::string>& module_args) {
  // Isolated mode (-I: no PYTHON* variables, no user site-packages, not the working directory on sys.path), so that
  // only Debian's packages and the renderer's own are imported, whatever the folder or the environment holds. The
  // package folder and the module name are put in place by the bootstrap below, from argv, never pasted into code.
  static constexpr const char* kBootstrap =
      "import runpy, sys; sys.path.insert(0, sys.argv.pop(1)); "
      "runpy.run_module(sys.argv.pop(1), run_name='__main__', alter_sys=True)";
  std::vector<std::string> args = {renderer.python.string(),      "-I",  "-c", kBootstrap,
                                   renderer.package_dir.string(), module};
  args.insert(args.end(), module_args.begin(), module_args.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  pid_t child = 0;
  if (const int error = ::posix_spawn(&child, argv[0], nullptr, nullptr, argv.data(), environ); error != 0) {
    throw io::OutputError(fmt::format("cannot start the report renderer {}: {}", args[0], std::strerror(error)));
  }
  int status = 0;
  bool passed_on = false;
  while (::waitpid(child, &status, 0) < 0) {
    if (errno != EINTR) throw io::OutputError(fmt::format("waiting for the report renderer: {}", std::strerror(errno)));
    if (sim::cancellation_requested() && !passed_on) {
      ::kill(child, SIGTERM);  // it may not share our process group (SIGTERM sent to emff alone)
      passed_on = true;
    }
  }
  sim::throw_if_cancelled("while the figures were being rendered");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = WIFEXITED(status) ? fmt::format("exit status {}", WEXITSTATUS(status))
                                              : fmt::format("killed by signal {}", WTERMSIG(status));
    throw io::OutputError(
        fmt::format("the report renderer ({} -m {}) failed ({}); its message is above", args[0], module, how));
  }
}

}  // namespace

void render(const Renderer& renderer, const fs::path& folder) {
  // --quiet: the renderer would name the staging folder; emff names the report where it ends up.
  run_module(renderer, "emff_report", {folder.string(), "--quiet"});
}

void render_formation_report(const Renderer& renderer, const fs::path& folder) {
  run_module(renderer, "emff_report.formation_report", {folder.string(), "--quiet"});
}

void render_ensemble_figure(const Renderer& renderer, const fs::path& json, const fs::path& out_stem) {
  run_module(renderer, "emff_report.ensemble_figures", {json.string(), out_stem.string()});
}

}  // namespace emff::reproduction
