#pragma once
// Everything of gbrl's model explanation, in one include (the ensembles are in gbrl/gbrl.hpp, which
// this includes, as gbrl/rl.hpp does).

#include "gbrl/gbrl.hpp"

#include "gbrl/explain/feature_importance.hpp"
#include "gbrl/explain/interventional_shap.hpp"
#include "gbrl/explain/path_dependent_shap.hpp"
#include "gbrl/explain/shap_values.hpp"
