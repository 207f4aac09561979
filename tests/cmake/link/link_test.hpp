#pragma once
// What the two translation units of the link test hand each other. Both include all of gbrl, so a
// function or variable defined in a header without `inline` is defined twice and the link fails.

#include <gbrl/gbrl.hpp>

#include <nlohmann/json.hpp>

namespace link_test {

using model_type = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;

/// link_a.cpp: a model stepped twice on fixed random data, and that data's predictions.
struct trained {
    nlohmann::json document;
    gbrl::row_matrix x;
    gbrl::row_matrix predictions;
};
trained train();

} // namespace link_test
