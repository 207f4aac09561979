#pragma once
// Everything gbrl offers, in one include.

#include "gbrl/core/config.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/core/rng.hpp"
#include "gbrl/core/threading.hpp"

#include "gbrl/data/binned_matrix.hpp"
#include "gbrl/data/candidate_generator.hpp"
#include "gbrl/data/category_dictionary.hpp"
#include "gbrl/data/feature_view.hpp"
#include "gbrl/data/matrix.hpp"
#include "gbrl/data/quantile.hpp"
#include "gbrl/data/string_matrix.hpp"
#include "gbrl/data/uniform.hpp"

#include "gbrl/split/cosine.hpp"
#include "gbrl/split/criterion.hpp"
#include "gbrl/split/histogram.hpp"
#include "gbrl/split/l2.hpp"
#include "gbrl/split/split_finder.hpp"

#include "gbrl/tree/greedy_forest.hpp"
#include "gbrl/tree/oblivious_forest.hpp"
#include "gbrl/tree/split_condition.hpp"

#include "gbrl/learners/greedy.hpp"
#include "gbrl/learners/oblivious.hpp"
#include "gbrl/learners/tree_learner.hpp"
#include "gbrl/learners/tree_settings.hpp"

#include "gbrl/leaf/leaf_rule.hpp"
#include "gbrl/leaf/mean_gradient.hpp"

#include "gbrl/backend/backend.hpp"
#include "gbrl/backend/cpu.hpp"

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/boosting/ensemble_settings.hpp"
#include "gbrl/boosting/learning_rate.hpp"
#include "gbrl/boosting/multi_rmse.hpp"
#include "gbrl/boosting/prediction_cache.hpp"
#include "gbrl/boosting/supervised_fit.hpp"

#include "gbrl/io/forest_json.hpp"
#include "gbrl/io/model_file.hpp"
