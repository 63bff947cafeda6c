#pragma once
// The paper's system with one of its LQR designs: the set-up shared by the closed-loop tests.
#include <string>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/sim/pair_closed_loop.hpp"
#include "support/parameter_sets.hpp"

namespace emff::test_support {

struct PaperDesign {
  explicit PaperDesign(const std::string& cost_level = "reasonable",
                       const model::TwoCraftParameters& parameters = paper_table2())
      : model(parameters),
        lin(linear::linearize_about_steady_spin(model, 0.0)),
        design(control::design_steady_spin_lqr(lin, control::paper_lqr_weights(), cost_level)),
        gain(design.lqr.K) {}

  model::TwoCraftModel model;
  linear::Linearization lin;
  control::SteadySpinLqr design;
  sim::PairClosedLoop::Gain gain;
};

}  // namespace emff::test_support
