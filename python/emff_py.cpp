// Python access to the paper's closed loop: the same C++ right-hand side and Jacobian that emff integrates, so a
// SciPy integrator can be timed on exactly the same model (bench/scipy_baseline.py).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/io/scenario.hpp"
#include "emff/sim/closed_loop_simulation.hpp"

namespace py = pybind11;
using namespace emff;

namespace {

/// The paper scenario's closed loop at one cost level.
class PaperClosedLoop {
 public:
  explicit PaperClosedLoop(const std::string& cost_level)
      : scenario_(io::paper_scenario()),
        model_(scenario_.parameters),
        linearization_(linear::linearize_about_steady_spin(model_, 0.0)),
        design_(control::design_steady_spin_lqr(linearization_, scenario_.lqr, cost_level)),
        loop_(model_, design_.lqr.K) {}

  Eigen::VectorXd rhs(double t, const Eigen::VectorXd& x) const {
    return loop_.state_derivative<double>(t, model::StateVector<double>(x));
  }
  Eigen::MatrixXd jacobian(double t, const Eigen::VectorXd& x) const { return loop_.jacobian(t, model::StateVector<double>(x)); }
  Eigen::VectorXd initial_state(double offset_fraction) const {
    model::StateVector<double> x = loop_.trim().state(0.0);
    x(model::kR) += offset_fraction * loop_.trim().radius_m;
    return x;
  }
  Eigen::VectorXd deviation(double t, const Eigen::VectorXd& x) const {
    return loop_.deviation<double>(t, model::StateVector<double>(x));
  }
  py::dict simulate(double offset_fraction, double horizon_s, double rtol, double output_interval_s) const {
    sim::SimulationOptions o;
    o.initial = sim::InitialDeviation::radial(offset_fraction * loop_.trim().radius_m);
    o.perturbation.size = 0.0;  // the same start as initial_state(offset_fraction)
    o.horizon_s = horizon_s;
    o.integrator.relative_tolerance = rtol;
    o.output_interval_s = output_interval_s;
    o.initial_output_until_s = 0.0;  // one uniform output grid, as given to SciPy's t_eval
    o.linear = false;
    const sim::SimulationResult r = sim::simulate_closed_loop(loop_, linearization_, o);
    py::dict d;
    d["wall_time_s"] = r.wall_time_s;
    d["steps"] = r.statistics.steps;
    d["rhs_evaluations"] = r.statistics.rhs_evaluations;
    d["jacobian_evaluations"] = r.statistics.jacobian_evaluations;
    d["converged"] = r.outcome.converged();
    d["times_s"] = r.times_s;
    d["final_state"] = Eigen::VectorXd(r.nonlinear_state.col(r.nonlinear_state.cols() - 1));
    return d;
  }

 private:
  io::Scenario scenario_;
  model::TwoCraftModel model_;
  linear::Linearization linearization_;
  control::SteadySpinLqr design_;
  sim::ClosedLoop loop_;
};

}  // namespace

PYBIND11_MODULE(emff_py, m) {
  m.doc() = "emff: the paper's closed loop (C++ model, AutoDiff Jacobian) for use from Python";
  py::class_<PaperClosedLoop>(m, "PaperClosedLoop")
      .def(py::init<const std::string&>(), py::arg("cost_level") = "reasonable")
      .def("rhs", &PaperClosedLoop::rhs, "ẋ = f(t, x), 22 states")
      .def("jacobian", &PaperClosedLoop::jacobian, "∂f/∂x (22×22), exact (AutoDiff)")
      .def("initial_state", &PaperClosedLoop::initial_state, py::arg("offset_fraction"))
      .def("deviation", &PaperClosedLoop::deviation, "Δx on the 18 paper states")
      .def("simulate", &PaperClosedLoop::simulate, py::arg("offset_fraction"), py::arg("horizon_s"), py::arg("rtol"),
           py::arg("output_interval_s") = 20.0, "emff's CVODE BDF run with its wall time and statistics");
}
