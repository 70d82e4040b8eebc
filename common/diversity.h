#pragma once
// Diverse weights for counterfactual reasoning: keep M of N belief samples by
// greedy farthest-point selection on cosine distance, so the planned
// trajectories answer "what if this w were true?" for weights that really
// differ.

#include <Eigen/Core>
#include <vector>

namespace cred {

// Cosine distance 1 − cos(u, v) ∈ [0, 2]; 1 when either vector is zero (its
// direction is undefined, so it is treated as unrelated to everything).
// Throws InvalidArgument on different sizes, empty or non-finite vectors.
double CosineDistance(const Eigen::VectorXd& u, const Eigen::VectorXd& v);

// Indices of `count` rows of samples (N×d), in the order chosen:
//  * the first is the sample nearest (by cosine distance) the belief mean, so
//    the set is anchored at the belief's most likely direction; when the mean
//    is zero every distance is 1 and the first sample is taken;
//  * each next one maximises its cosine distance to the nearest sample
//    already chosen.
// Ties go to the lowest index, so the result is deterministic. When
// count ≥ N every index is returned (still in greedy order). Throws
// InvalidArgument when samples are empty or not finite, count < 1, or the
// mean's dimension differs.
std::vector<int> SelectDiverseWeights(const Eigen::MatrixXd& samples, int count,
                                      const Eigen::VectorXd& belief_mean);
// As above with the belief mean taken as the mean of the rows of samples.
std::vector<int> SelectDiverseWeights(const Eigen::MatrixXd& samples, int count);

}  // namespace cred
