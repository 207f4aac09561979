#pragma once
// Configuration shared by every header: the index type and the host/device marker.

#include <cstdint>

#if defined(__CUDACC__)
#define GBRL_HOST_DEVICE __host__ __device__
#else
#define GBRL_HOST_DEVICE
#endif

namespace gbrl {

/// Row and column counts and offsets. Signed, like Eigen::Index, so differences never wrap.
using index_t = std::int64_t;

/// Categorical code given to a category the dictionary has never seen; it equals no split's category,
/// so such a sample always takes the "not equal" (left) branch.
inline constexpr std::int32_t k_unseen_category = -1;

/// Deepest tree any learner grows. Oblivious trees have 2^depth leaves, so this also bounds memory.
inline constexpr int k_max_tree_depth = 16;

/// Largest number of split thresholds per numeric feature: bin indices are 16-bit.
inline constexpr int k_max_bins = 65535;

} // namespace gbrl
