// Mixed observations through the RL layer: the inventory example of docs/environments.md (numeric,
// closed categorical and open categorical columns) in the vectorised environment, the actor-critics
// and the on-policy trainer, with checkpoints.

#include "../../examples/inventory/inventory.hpp"

#include <catch2/catch.hpp>
#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/envs/minigrid.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/envs/vector_env.hpp>
#include <gbrl/rl/losses/ppo.hpp>
#include <gbrl/rl/trainers/checkpoint.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <filesystem>
#include <string>
#include <type_traits>

#include "support/temporary_folder.hpp"

namespace {

using inventory_example::inventory;
using shop = gbrl::time_limit<inventory>;
using ensemble_type = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;

static_assert(gbrl::environment<inventory> && gbrl::environment<shop>);
static_assert(gbrl::json_state_environment<shop> && !gbrl::settable_environment<shop>);
static_assert(gbrl::observation_size<shop> == 2 && gbrl::categorical_size<shop> == 3);

/// The inventory shop with a broken weekday: the code it reports is outside the vocabulary.
struct broken_shop : inventory {
    observation_type reset(std::uint64_t seed) { return broken(inventory::reset(seed)); }
    observation_type reset() { return broken(inventory::reset()); }
    gbrl::step_result<observation_type> step(int action) {
        auto result = inventory::step(action);
        result.observation = broken(result.observation);
        return result;
    }
    static observation_type broken(observation_type o) {
        o.codes[0] = 9;
        return o;
    }
};

gbrl::rl::on_policy_config shop_config(long long steps) {
    gbrl::rl::on_policy_config c;
    c.env = std::string(inventory::k_id);
    c.n_envs = 8;
    c.n_steps = 56;
    c.batch_size = 112;
    c.n_epochs = 4;
    c.gamma = 0.95;
    c.gae_lambda = 0.95;
    c.policy_lr = 0.1;
    c.value_lr = 0.05;
    c.total_steps = steps;
    c.seed = 5;
    return c;
}

template <class ActorCritic>
using shop_trainer = gbrl::rl::on_policy_trainer<ActorCritic, gbrl::rl::categorical, gbrl::rl::ppo, shop>;

/// The trainer's state without wall-clock fields and reports (see trainer_test.cpp).
nlohmann::json without_timing(nlohmann::json state) {
    state.erase("seconds");
    state.erase("history");
    return state;
}

} // namespace

TEST_CASE("a vector environment carries numeric columns, codes and interned open strings", "[rl][mixed]") {
    gbrl::vector_env<shop> envs(4, shop{});
    const gbrl::row_matrix& first = envs.reset(11);
    CHECK(first.cols() == 2);
    CHECK(envs.codes().rows() == 4);
    CHECK(envs.codes().cols() == 3);
    const gbrl::category_dictionary& categories = envs.categories();
    REQUIRE(categories.n_features() == 3);
    CHECK(categories.names(0).front() == "Mon");
    CHECK(categories.size(1) == 4);
    CHECK(categories.names(2) == std::vector<std::string>{"none"});

    // Every copy's codes are the environment's own, and open strings get the next codes in order.
    std::vector<int> actions(4, 1);
    for (int t = 0; t < 200; ++t) {
        const auto& result = envs.step(std::span<const int>(actions));
        for (gbrl::index_t i = 0; i < 4; ++i) {
            CHECK(result.codes(i, 0) >= 0);
            CHECK(result.codes(i, 0) < 7);
            CHECK(result.codes(i, 2) < categories.size(2));
        }
    }
    REQUIRE(categories.size(2) > 1);
    CHECK(categories.name(2, 1).rfind("campaign-", 0) == 0);
    CHECK(categories.name(2, 0) == "none");
}

TEST_CASE("a code outside its column's vocabulary names the environment, the column and the value",
          "[rl][mixed][bad_input]") {
    gbrl::vector_env<broken_shop> envs(2, broken_shop{});
    try {
        envs.reset(1);
        FAIL("no error");
    } catch (const gbrl::value_error& failure) {
        const std::string message = failure.what();
        CHECK(message.find("Inventory-v0") != std::string::npos);
        CHECK(message.find("\"weekday\"") != std::string::npos);
        CHECK(message.find("code 9") != std::string::npos);
    }
}

TEST_CASE("a badly declared categorical space is refused", "[rl][mixed][bad_input]") {
    gbrl::categorical_space twice{{{"colour", {"red", "red"}, false}}};
    CHECK_THROWS_WITH(twice.validate("Paint-v0"), Catch::Contains("\"red\" twice"));
    gbrl::categorical_space open_first{{{"tag", {}, true}, {"colour", {"red"}, false}}};
    CHECK_THROWS_WITH(open_first.validate("Paint-v0"), Catch::Contains("open columns go last"));
    gbrl::categorical_space empty{{{"colour", {}, false}}};
    CHECK_THROWS_WITH(empty.validate("Paint-v0"), Catch::Contains("empty vocabulary"));
}

TEST_CASE("actor-critics on mixed observations predict from codes seeded with the vocabularies", "[rl][mixed]") {
    const auto config = shop_config(1000);
    const auto settings = gbrl::rl::actor_critic_settings_for(config, shop{}, 4);
    CHECK(settings.n_numeric == 2);
    CHECK(settings.n_categorical == 3);
    gbrl::rl::shared_actor_critic<ensemble_type> shared(settings);
    gbrl::rl::separate_actor_critic<ensemble_type> separate(settings);
    CHECK(shared.categories().names(1) == inventory::categorical_space().columns[1].vocabulary);
    CHECK(separate.categories().names(0) == inventory::categorical_space().columns[0].vocabulary);

    gbrl::row_matrix numeric = gbrl::row_matrix::Random(64, 2).cwiseAbs();
    gbrl::code_matrix codes(64, 3);
    for (gbrl::index_t i = 0; i < 64; ++i) codes.row(i) << static_cast<int>(i % 7), static_cast<int>(i % 4), 0;
    // Gradients that only the product column explains: the tree must split on it.
    gbrl::row_matrix policy_gradients = gbrl::row_matrix::Zero(64, 4);
    std::vector<float> value_gradients(64);
    for (gbrl::index_t i = 0; i < 64; ++i) {
        policy_gradients(i, 0) = codes(i, 1) == 2 ? 1.0F : -1.0F;
        value_gradients[static_cast<std::size_t>(i)] = codes(i, 1) == 2 ? -1.0F : 0.5F;
    }
    shared.step(numeric, codes, policy_gradients, value_gradients);
    separate.step(numeric, codes, policy_gradients, value_gradients);
    const gbrl::row_matrix a = shared.predict_raw(numeric, codes);
    const gbrl::row_matrix b = separate.predict_raw(numeric, codes);
    for (gbrl::index_t i = 0; i < 64; ++i) {
        const bool milk = codes(i, 1) == 2;
        CHECK((milk ? a(i, 0) < 0 : a(i, 0) > 0));
        CHECK((milk ? b(i, 4) > 0 : b(i, 4) < 0));
    }
    // The numeric-only overloads cannot be used on a model with categorical columns.
    CHECK_THROWS_AS(shared.predict_raw(numeric), gbrl::shape_error);

    // A new open-column string reaches the ensembles' dictionaries with the environment's code.
    gbrl::category_dictionary grown = shared.categories();
    grown.encode(2, "campaign-1", gbrl::unseen_category::add);
    shared.extend_categories(grown);
    separate.extend_categories(grown);
    CHECK(shared.categories().find(2, "campaign-1") == 1);
    CHECK(separate.categories().find(2, "campaign-1") == 1);
}

TEST_CASE("the trainer checks the model's columns and categories against the environment", "[rl][mixed][trainer]") {
    const auto config = shop_config(1000);
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    auto settings = gbrl::rl::actor_critic_settings_for(config, shop{}, 4);
    const auto ppo = gbrl::rl::ppo_of(config);

    auto numeric_only = gbrl::rl::actor_critic_settings_of(config, 2, 4);
    CHECK_THROWS_WITH(shop_trainer<ac>(config, ac(numeric_only), gbrl::rl::categorical(4), ppo, shop{}),
                      Catch::Contains("2 numeric and 3 categorical columns"));
    auto renamed = settings;
    renamed.categories[1][2] = "cheese";
    CHECK_THROWS_WITH(shop_trainer<ac>(config, ac(renamed), gbrl::rl::categorical(4), ppo, shop{}),
                      Catch::Contains("column \"product\""));
    CHECK_THROWS_AS(shop_trainer<ac>(config, ac(settings), gbrl::rl::categorical(3), ppo, shop{}), gbrl::shape_error);
    auto missing_vocabulary = settings;
    missing_vocabulary.categories.pop_back();
    CHECK_THROWS_AS(ac(missing_vocabulary), gbrl::shape_error);
}

TEMPLATE_TEST_CASE("PPO on mixed observations learns, and a resumed run equals an uninterrupted one",
                   "[rl][mixed][trainer][checkpoint]", gbrl::rl::shared_actor_critic<ensemble_type>,
                   gbrl::rl::separate_actor_critic<ensemble_type>) {
    const auto config = shop_config(8 * 56 * 8);
    const auto settings = gbrl::rl::actor_critic_settings_for(config, shop{}, 4);
    const auto ppo = gbrl::rl::ppo_of(config);
    shop_trainer<TestType> whole(config, TestType(settings), gbrl::rl::categorical(4), ppo, shop{});
    const auto untrained = whole.evaluate(40, 77, shop{});
    whole.train();
    const auto trained = whole.evaluate(40, 77, shop{});
    // The untrained policy's mode never orders (equal logits pick action 0) and loses goodwill every
    // day; 100k steps of train_inventory take it from -13.6 to +10.1, and these 3,584 must already
    // gain more than 1.0.
    CHECK(trained.mean_return > untrained.mean_return + 1.0);
    // The open column's campaigns reached the model's dictionary.
    CHECK(whole.model().categories().size(2) > 1);

    shop_trainer<TestType> first(config, TestType(settings), gbrl::rl::categorical(4), ppo, shop{});
    first.train_until(config.total_steps / 2);
    // A folder of this process's own: CTest runs the two template instances at the same time.
    const auto folder = gbrl_test::unique_temp_path("gbrl_mixed_checkpoint");
    std::filesystem::remove_all(folder);
    gbrl::rl::save_checkpoint(first, folder);
    auto resumed = gbrl::rl::load_checkpoint<shop_trainer<TestType>>(folder, config, settings, gbrl::rl::categorical(4),
                                                                     ppo, shop{});
    resumed.train();
    CHECK(resumed.model().n_trees() == whole.model().n_trees());
    CHECK(without_timing(resumed.state_json()) == without_timing(whole.state_json()));
    CHECK(resumed.evaluate(10, 5, shop{}).mean_return == whole.evaluate(10, 5, shop{}).mean_return);
    std::filesystem::remove_all(folder);
}

TEST_CASE("PPO on MiniGrid resumes from a portable checkpoint exactly", "[rl][mixed][trainer][checkpoint][minigrid]") {
    gbrl::rl::on_policy_config config;
    config.env = "MiniGrid-DoorKey-5x5-v0";
    config.n_envs = 4;
    config.n_steps = 64;
    config.batch_size = 128;
    config.n_epochs = 2;
    config.gamma = 0.99;
    config.gae_lambda = 0.95;
    config.policy_lr = 0.17055;
    config.value_lr = 0.010032;
    config.total_steps = 4 * 64 * 4;
    config.seed = 9;
    using ac = gbrl::rl::shared_actor_critic<ensemble_type>;
    using trainer_type = gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, gbrl::minigrid_env>;
    const gbrl::minigrid_env prototype(config.env);
    const auto settings = gbrl::rl::actor_critic_settings_for(config, prototype, 7);
    CHECK(settings.n_numeric == 0);
    CHECK(settings.n_categorical == 51);
    const auto ppo = gbrl::rl::ppo_of(config);
    trainer_type whole(config, ac(settings), gbrl::rl::categorical(7), ppo, prototype);
    whole.train();
    CHECK(whole.model().n_trees() == 4 * 2 * 2);

    // The rollout's prediction memo changes nothing but the work: the same run without it ends in the
    // same state, bit for bit, having predicted every row.
    auto unmemoized = config;
    unmemoized.memoize_predictions = false;
    trainer_type plain(unmemoized, ac(settings), gbrl::rl::categorical(7), ppo, prototype);
    plain.train();
    CHECK(without_timing(plain.state_json()) == without_timing(whole.state_json()));
    CHECK(plain.timing().reused_rows == 0);
    CHECK(whole.timing().reused_rows > 0);
    CHECK(whole.timing().predicted_rows + whole.timing().reused_rows == plain.timing().predicted_rows);

    trainer_type first(config, ac(settings), gbrl::rl::categorical(7), ppo, prototype);
    first.train_until(config.total_steps / 2);
    const auto folder = gbrl_test::unique_temp_path("gbrl_minigrid_checkpoint");
    std::filesystem::remove_all(folder);
    gbrl::rl::save_checkpoint(first, folder);
    auto resumed =
        gbrl::rl::load_checkpoint<trainer_type>(folder, config, settings, gbrl::rl::categorical(7), ppo, prototype);
    resumed.train();
    CHECK(without_timing(resumed.state_json()) == without_timing(whole.state_json()));
    // The environments were saved as JSON, not as bytes.
    CHECK(whole.state_json().at("envs").contains("env_states"));
    CHECK(resumed.evaluate(3, 1, prototype).mean_return == whole.evaluate(3, 1, prototype).mean_return);
    // A model of MiniGrid's Fetch family has another mission vocabulary: refused for DoorKey.
    const gbrl::minigrid_env fetch("MiniGrid-Fetch-5x5-N2-v0");
    const auto fetch_settings = gbrl::rl::actor_critic_settings_for(config, fetch, 7);
    CHECK_THROWS_WITH(trainer_type(config, ac(fetch_settings), gbrl::rl::categorical(7), ppo, prototype),
                      Catch::Contains("\"mission\""));
    std::filesystem::remove_all(folder);
}
