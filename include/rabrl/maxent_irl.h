#pragma once
// The baseline (paper model iii; Ziebart 2008 as used by Wigness et al. 2018): maximise
//   L(w) = sum_i log P(xi_i | w)  (- l2/2 |w - w0|^2, off by default)
// over continuous w from w0 with L-BFGS and a backtracking (Armijo) line search, using the
// exact gradient of robot_model.h. A feature with no cell in the map has f = mu = 0 and no
// share in kappa, so its gradient is exactly zero and it keeps w0: the paper's mud.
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
  int threads = 0;
  bool Validate(std::string* error) const;
};

struct MaxEntIrlSummary {
  int iterations = 0;
  int evaluations = 0;
  double log_likelihood = 0.0;
  double gradient_norm = 0.0;
  bool converged = false;
  std::string termination;
  std::string BriefReport() const;
  std::string FullReport() const;
};

struct MaxEntIrlResult {
  std::vector<double> weights;
  MaxEntIrlSummary summary;
};

// The objective and its gradient at w (sum over demonstrations).
double MaxEntObjective(const RobotModel& model, const std::vector<Demonstration>& demos,
                       const std::vector<double>& w, std::vector<double>* gradient, int threads);

MaxEntIrlResult FitMaxEntIrl(const RobotModel& model, const std::vector<Demonstration>& demos,
                             const MaxEntIrlOptions& options);

}  // namespace rabrl
