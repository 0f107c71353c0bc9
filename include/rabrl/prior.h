#pragma once
// Priors over the reward space (paper Sec. III-D).
//   uniform   (Eq. 11): P(w) = 0 if all weights are equal, else uniform. Under the gauge
//             seen-max (reward_space.h) "all weights" are the seen ones, and only when there are
//             two or more; over the paper's W^D it is 1 / (|R| - |W|) as printed.
//   dirichlet (Eqs. 12-13): P(w) proportional to prod_i softmax(w)_i^(alpha_i - 1), every
//             alpha_i > 1, normalised over the space (softmax ignores a common shift, so
//             the gauge changes only which vectors are summed).
//   flat      : P(w) = 1 / |R| (all-equal vectors included; a reference point).
#include <string>
#include <vector>

#include "rabrl/reward_space.h"

namespace rabrl {

enum class PriorKind { kUniform, kDirichlet, kFlat };
const char* PriorKindToString(PriorKind k);
bool StringToPriorKind(const std::string& text, PriorKind* k);

// log P(w) for every vector of the space (-inf for probability zero), normalised over R. For a
// space that sums its unseen features out (RewardSpace::SumUnseen): the seen block's prior,
// P_S(b) = sum over the unseen weights of P(b, x) (unseen_sum.h).
// Throws Error for a dirichlet prior whose alpha is missing, of the wrong size, or not > 1, and
// for a uniform prior over a space with D = 1 (every vector has all weights equal).
std::vector<double> LogPrior(const RewardSpace& space, PriorKind kind,
                             const std::vector<double>& alpha = {});

// log-sum-exp of a vector (-inf for an empty or all -inf input).
double LogSumExp(const std::vector<double>& x);

}  // namespace rabrl
