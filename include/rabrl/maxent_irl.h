#pragma once
// The baseline (paper model iii; Ziebart 2008 as used by Wigness et al. 2018), on the same robot
// model as RABRL (rationality.h): maximise
//   L(w, tau) = sum_i log P(xi_i | w, tau)  (- l2/2 |w - w0|^2, off by default),
//   P(xi | w, tau) = exp(-tau C_w(xi)) / Z,
// over continuous w from w0 and ln tau in [ln tau_min, ln tau_max] (a bound constraint: an
// active set holds ln tau on a bound while descent would leave the range, L-BFGS works on the
// free parameters, and the line search projects onto the range), with L-BFGS and a
// backtracking (Armijo) line search, using the exact gradients
//   dL/dw      = tau sum_i [(f_i - mu) - (L_i - E[L]) phi(s*)]      (robot_model.h, at tau w)
//   dL/dln tau = sum_i (E[tau C_w] - tau C_w(xi_i)).
// A feature with no cell in the map has f = mu = 0 and no share in kappa, so its gradient is
// exactly zero and it keeps w0: the paper's mud. learn_tau = false fixes tau at initial_tau
// (1: the model without tau).
#include <string>
#include <vector>

#include "rabrl/demonstration.h"
#include "rabrl/robot_model.h"

namespace rabrl {

struct MaxEntIrlOptions {
  std::vector<double> initial_weights;  // w0; empty = all zero
  int max_iterations = 200;
  double gradient_tolerance = 1e-5;  // stop when |grad| / number of demos is below
  double l2 = 0.0;                   // optional ridge toward w0
  int memory = 8;                    // L-BFGS history
  bool learn_tau = true;
  double tau_min = 1.0, tau_max = 64.0;  // as RABRL's prior range (rationality.h)
  double initial_tau = 1.0;
  int threads = 0;
  bool Validate(std::string* error) const;
};

struct MaxEntIrlSummary {
  int iterations = 0;
  int evaluations = 0;
  double log_likelihood = 0.0;
  double gradient_norm = 0.0;
  double tau = 1.0;
  bool tau_at_bound = false;  // within 1% (in ln tau) of tau_min or tau_max
  bool converged = false;
  std::string termination;
  std::string BriefReport() const;
  std::string FullReport() const;
};

struct MaxEntIrlResult {
  std::vector<double> weights;  // in costmap units (b the planning scale)
  double tau = 1.0;
  MaxEntIrlSummary summary;
};

// The objective and its gradient at (w, tau) (sum over demonstrations); gradient has D + 1
// entries, the last d/d ln tau, when tau_gradient is set.
double MaxEntObjective(const RobotModel& model, const std::vector<Demonstration>& demos,
                       const std::vector<double>& w, std::vector<double>* gradient, int threads,
                       double tau = 1.0, bool tau_gradient = false);

MaxEntIrlResult FitMaxEntIrl(const RobotModel& model, const std::vector<Demonstration>& demos,
                             const MaxEntIrlOptions& options);

}  // namespace rabrl
