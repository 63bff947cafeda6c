#pragma once
/// The report renderer, python/emff_report, found at run time next to the executable and started without a shell.
#include <filesystem>
#include <string>

namespace emff::reproduction {

struct Renderer {
  std::filesystem::path python;       ///< the interpreter (Debian's /usr/bin/python3, with numpy and matplotlib)
  std::filesystem::path package_dir;  ///< the folder that holds emff_report/
};

/// emff_report in <dir of the running executable>/../share/emff/python, the same place in the build tree
/// (build/<preset>/share/...) and in an installed prefix (<prefix>/share/...). Throws io::OutputError naming where it
/// looked when it is not there, or when the interpreter is not executable.
Renderer find_renderer(const std::filesystem::path& python);

/// Runs the package's __main__ (as `python -m emff_report FOLDER --quiet` would) in Python's isolated mode (-I: no
/// PYTHON* variables, no user site, not the working directory) with package_dir first on sys.path, from an argv
/// array (posix_spawn): no shell ever sees the folder's name. Throws io::OutputError when it cannot start or exits
/// non-zero (with its exit status), and sim::Cancelled after passing SIGTERM on when the user interrupts the wait.
void render(const Renderer& renderer, const std::filesystem::path& folder);

/// A formation's report folder (reproduce_formation): figures and report.md/.html from
/// python/emff_report/formation_report.py, started the same way.
void render_formation_report(const Renderer& renderer, const std::filesystem::path& folder);
/// The figure of an ensemble (roa, sweep, montecarlo) from its JSON: <out_stem>.png and <out_stem>.svg, written
/// atomically by python/emff_report/ensemble_figures.py, started the same way.
void render_ensemble_figure(const Renderer& renderer, const std::filesystem::path& json,
                            const std::filesystem::path& out_stem);

}  // namespace emff::reproduction
