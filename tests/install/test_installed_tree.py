"""emff installed into a temporary prefix and used as a user would: the C++ example built with find_package(emff)
and with pkg-config, the Python examples against the installed package, the installed CLI with its renderer.

Nothing here reads the build tree except to install it: every program runs from the prefix.
"""
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

BUILD = pathlib.Path(os.environ["EMFF_BUILD_DIR"])
SOURCE = pathlib.Path(os.environ["EMFF_SOURCE_DIR"])
CXX = os.environ.get("EMFF_CXX", "c++")


def run(args, **kwargs):
    result = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600, **kwargs)
    assert result.returncode == 0, f"{args}\n{result.stdout}\n{result.stderr}"
    return result.stdout


@pytest.fixture(scope="module")
def prefix(tmp_path_factory):
    root = tmp_path_factory.mktemp("prefix")
    run(["cmake", "--install", BUILD, "--prefix", root])
    return root


def clean_environment(**extra):
    """The environment without anything that would find the build tree instead of the prefix."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PKG_CONFIG_PATH", "CMAKE_PREFIX_PATH")}
    env.update(extra)
    return env


def test_the_prefix_holds_library_headers_packages_and_programs(prefix):
    for relative in ("lib/libemff.a", "include/emff/version.hpp", "include/emff/io/embedded_scenario.hpp",
                     "include/emff/reproduction/summary_schema.hpp", "include/emff/sim/closed_loop_run.hpp",
                     "lib/cmake/emff/emffConfig.cmake", "lib/cmake/emff/emffConfigVersion.cmake",
                     "lib/cmake/emff/FindSLICOT.cmake", "lib/pkgconfig/emff.pc", "bin/emff",
                     "share/emff/python/emff_report/__init__.py", "lib/python3/dist-packages/emff/__init__.py",
                     "lib/python3/dist-packages/emff/_core.pyi", "lib/python3/dist-packages/emff/py.typed"):
        assert (prefix / relative).is_file(), relative
    assert list((prefix / "lib/python3/dist-packages/emff").glob("_core.cpython-*.so"))
    assert not list(prefix.rglob("__pycache__"))


def check_spin_analysis(output):
    assert "open loop: largest Re λ" in output and "(unstable), controllable: yes" in output
    for level in ("cheap", "reasonable", "expensive"):
        assert f"{level}" in output
    assert output.count("converged") == 3


def test_cpp_example_builds_with_find_package(prefix, tmp_path):
    build = tmp_path / "build"
    run(["cmake", "-S", SOURCE / "examples" / "cpp", "-B", build, f"-DCMAKE_PREFIX_PATH={prefix}",
         f"-DCMAKE_CXX_COMPILER={CXX}"], env=clean_environment())
    run(["cmake", "--build", build], env=clean_environment())
    check_spin_analysis(run([build / "spin_analysis"]))
    # And from a scenario file, as its usage says.
    check_spin_analysis(run([build / "spin_analysis", SOURCE / "scenarios" / "paper.toml"]))


def test_cpp_example_builds_with_pkg_config(prefix, tmp_path):
    env = clean_environment(PKG_CONFIG_PATH=str(prefix / "lib" / "pkgconfig"))
    flags = run(["pkg-config", "--cflags", "--libs", "emff"], env=env).split()
    assert f"-I{prefix}/lib/pkgconfig/../../include" in flags and "-DEIGEN_MPL2_ONLY" in flags
    exe = tmp_path / "spin_analysis"
    run([CXX, "-O0", SOURCE / "examples" / "cpp" / "spin_analysis.cpp", "-o", exe, *flags], env=env)
    check_spin_analysis(run([exe]))


@pytest.mark.parametrize("script", sorted(p.name for p in (SOURCE / "examples" / "python").glob("*.py")))
def test_python_examples_run_against_the_installed_package(prefix, tmp_path, script):
    env = clean_environment(PYTHONPATH=str(prefix / "lib" / "python3" / "dist-packages"))
    where = run([sys.executable, "-c", "import emff; print(emff.__file__)"], env=env, cwd=tmp_path)
    assert where.strip().startswith(str(prefix)), where
    out = run([sys.executable, SOURCE / "examples" / "python" / script, tmp_path], env=env, cwd=tmp_path)
    assert out.strip()
    if script.startswith("03"):
        assert (tmp_path / "attitude_error.png").stat().st_size > 10_000


def test_installed_cli_finds_its_renderer(prefix, tmp_path):
    exe = prefix / "bin" / "emff"
    assert run([exe, "--version"]).startswith("emff ")
    run([exe, "roa", "--x", "alpha1:-0.1:0.1:2", "--horizon", "600", "--out", tmp_path, "--quiet"],
        env=clean_environment(), cwd=tmp_path)
    assert (tmp_path / "roa_reasonable_alpha1.png").stat().st_size > 1000
    assert shutil.which("emff", path=str(prefix / "bin"))


def readme_block(heading, language):
    text = (SOURCE / "README.md").read_text(encoding="utf-8")
    section = text.split(heading, 1)[1]
    return re.search(rf"```{language}\n(.*?)```", section, re.S).group(1)


def test_readme_python_quick_start_runs_against_the_installed_package(prefix, tmp_path):
    env = clean_environment(PYTHONPATH=str(prefix / "lib" / "python3" / "dist-packages"))
    script = tmp_path / "quick_start.py"
    script.write_text(readme_block("### From Python", "python"))
    out = run([sys.executable, script], env=env, cwd=tmp_path).splitlines()
    # What its comments promise: Eq. 49's dipole and Eq. 56's rate, and Sec. V's three verdicts.
    assert "μ0 17130 A·m²" in out[0] and "RW-3 -2855" in out[0]
    assert [line.split()[:2] for line in out[1:]] == [["10", "converged"], ["35", "converged"], ["40", "diverged"]]


def test_readme_cmake_quick_start_is_the_examples(prefix):
    snippet = readme_block("### From C++", "cmake")
    cmake = (SOURCE / "examples" / "cpp" / "CMakeLists.txt").read_text()
    assert "find_package(emff CONFIG REQUIRED)" in snippet and "emff::emff" in snippet
    assert "find_package(emff 0.1 CONFIG REQUIRED)" in cmake and "emff::emff" in cmake
