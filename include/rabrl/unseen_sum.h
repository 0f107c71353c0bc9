#pragma once
// Exact sums over the unseen features of a reward space that enumerates only its seen block
// (RewardSpace::SumUnseen; docs/model.md, "Many classes").
//
// A feature without cells on the training map enters no likelihood, so with b the seen block
// and x the U unseen weights, P(b, x | D) ~ P(b, x) L(b). Every prior of prior.h factors as
//   P(b, x) ~ f(b) prod_k theta_k(x_k) g(b, N(x)),
// N(x) the number of unseen features at each value of W (a composition of U into |W| parts):
//   flat          f = 1, theta = 1, g = 1
//   uniform       seen-max gauge: f(b) = 0 for an all-equal seen block (two or more seen
//                 features), theta = 1, g = 1; no gauge (W^D, Eq. 11 over every feature):
//                 f = 1, theta = 1, g(b, N) = 0 when b = c 1 and N = U e_c (all D equal)
//   dirichlet     f(b) = exp(sum_seen (alpha_i - 1) b_i), theta_k(v) = exp((alpha_k - 1) v),
//                 g(b, N) = (sum_seen e^(b_i) + sum_v N_v e^v)^-(A - D),  A = sum_i alpha_i
// (the softmax's normaliser couples every feature; it depends on x only through N). So
//   F(N) = sum over x with N(x) = N of prod_k theta_k(x_k)
// is a dynamic programme over the unseen features, one at a time, on compositions (polynomial:
// C(U + |W|, |W|) states over all levels; 8.1e5 at U = 64, |W| = 4), and
//   P_S(b)       ~ f(b) sum_N F(N) g(b, N)                         (the seen block's prior)
//   P(x_k = v|D) = theta_k(v) dZ/dtheta_k(v) / Z,  Z = sum_N F(N) T(N),
//                  T(N) = sum_b L(b) f(b) g(b, N)
// by one backward (adjoint) pass of the same programme. All in log space. The flat prior and
// the uniform one under the seen-max gauge need no programme: the unseen marginals are exactly
// uniform there.
#include <vector>

#include "rabrl/prior.h"
#include "rabrl/reward_space.h"

namespace rabrl {

class UnseenSum {
 public:
  // Throws Error for a space without summed features, a Dirichlet alpha of the wrong size or not
  // > 1, and a programme of more than 5e7 states (the message names U, |W| and the count).
  UnseenSum(const RewardSpace& space, PriorKind kind, const std::vector<double>& alpha = {});

  // log P_S(b) per enumerated vector, normalised over the whole space (-inf where zero).
  std::vector<double> LogBlockPrior() const;
  // Per summed feature (in feature order), its posterior marginal over W, given per enumerated
  // vector log L(b) (NaN or -inf where the prior is zero: not used).
  std::vector<std::vector<double>> Marginals(const std::vector<double>& log_likelihood) const;
  // The mode of P(b, x | D): *block the enumerated vector, *digits the digits of the summed
  // features (in feature order). Ties: the first block vector in enumeration order, then the
  // first composition N in the programme's order (all at min W first) with, among features of
  // equal alpha, lower values on earlier features.
  void Mode(const std::vector<double>& log_likelihood, long* block, std::vector<int>* digits) const;
  // log P(b, x) of the whole vector (enumerated vector i, summed digits in feature order).
  double LogPrior(long i, const std::vector<int>& digits) const;

 private:
  double LogF(long i) const;                 // log f(b)
  double LogG(long i, std::size_t n) const;  // log g(b, N) for a composition of the last level
  double LogTheta(int j, int v) const;       // of summed feature j (0..U-1)
  void BuildProgramme();
  // The index of a composition within its level (the combinatorial number system).
  std::size_t Rank(const int* counts) const;

  const RewardSpace& space_;
  PriorKind kind_;
  std::vector<double> alpha_;
  std::vector<int> summed_;  // feature indices
  int K_ = 0, U_ = 0;
  bool coupled_ = false;  // theta or g not constant: the programme is needed
  double excess_ = 0.0;   // A - D (dirichlet)
  // Compositions per level j = 0..U (counts of the first j summed features per value), their
  // successors (level j, composition c, value v) -> composition at level j + 1, and log F.
  std::vector<std::vector<double>> binom_;  // C(n, k), n <= U + K, k <= K
  std::vector<std::vector<int>> counts_;    // level -> flattened K counts per composition
  std::vector<std::vector<int>> next_;      // level -> composition * K + v
  std::vector<std::vector<double>> log_f_;
  std::vector<double> unseen_exp_;  // last level: sum_v N_v e^(W_v)
  std::vector<double> seen_exp_;    // per enumerated vector: sum over seen of e^(b_i)
  std::vector<int> constant_;       // per enumerated vector: the digit all seen share, or -1
  double log_norm_ = 0.0;           // log of the prior's sum over the whole space
};

}  // namespace rabrl
