// How gbrl's threads behave when the machine's cores are busy with other work:
// one tree fit at N 2048, a predict of 2,048 rows on 1,000 trees, and a short PPO CartPole run, each
// with 1 and with 2 threads, first on the idle machine and then beside a load generator this program
// starts (one busy process per core) and stops itself. Reports medians and the ratio of the
// 2-thread time to the 1-thread time in the same setting; the target is at most 1.5 under load.
//
//   gbrl_bench_under_load [--repetitions 7] [--out under_load.json]

#include "harness.hpp"

#include <gbrl/gbrl.hpp>
#include <gbrl/rl/actor_critic.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/envs/cartpole.hpp>
#include <gbrl/rl/envs/time_limit.hpp>
#include <gbrl/rl/losses/ppo.hpp>
#include <gbrl/rl/trainers/from_config.hpp>
#include <gbrl/rl/trainers/on_policy_trainer.hpp>

#include <csignal>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <sched.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

using gbrl::index_t;

/// One busy process per core until stopped: what "both cores busy elsewhere" means here.
class load_generator {
  public:
    explicit load_generator(unsigned processes) {
        for (unsigned k = 0; k < processes; ++k) {
            const pid_t child = ::fork();
            if (child == 0) {
                volatile double x = 1;
                for (;;) x = x * 1.0000001 + 1e-9;
            }
            children_.push_back(child);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(200)); // let them start
    }
    ~load_generator() {
        for (const pid_t child : children_) ::kill(child, SIGKILL);
        for (const pid_t child : children_) ::waitpid(child, nullptr, 0);
    }
    load_generator(const load_generator&) = delete;
    load_generator& operator=(const load_generator&) = delete;

  private:
    std::vector<pid_t> children_;
};

gbrl::row_matrix random_matrix(gbrl::rng& random, index_t rows, index_t cols) {
    gbrl::row_matrix m(rows, cols);
    for (index_t i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(random.uniform() - 0.5);
    return m;
}

struct case_result {
    std::string name;
    std::string setting;
    double one_thread = 0;
    double two_threads = 0;
};

/// Median wall seconds of repetitions calls after one untimed warm-up call.
double median_of(const std::function<void()>& call, int repetitions) {
    call();
    std::vector<double> seconds;
    for (int k = 0; k < repetitions; ++k) seconds.push_back(gbrl::bench::seconds_of(call));
    return gbrl::bench::summarize(seconds).median;
}

} // namespace

int main(int argc, char** argv) {
    int repetitions = 7;
    std::string out = "under_load.json";
    for (int k = 1; k + 1 < argc; k += 2) {
        const std::string key = argv[k];
        if (key == "--repetitions") repetitions = std::stoi(argv[k + 1]);
        if (key == "--out") out = argv[k + 1];
    }
    gbrl::rng random(7);
    const gbrl::row_matrix x = random_matrix(random, 2048, 64);
    const gbrl::row_matrix g = random_matrix(random, 2048, 1);
    const auto fit_with = [&](int threads) {
        gbrl::ensemble_settings s;
        s.n_outputs = 1;
        s.n_numeric = 64;
        s.tree.max_depth = 4;
        s.tree.n_bins = 256;
        s.learning_rates = {{0, 1, {gbrl::schedule_kind::constant, 0.1, 0.1, 0}}};
        s.n_threads = threads;
        return s;
    };
    gbrl::ensemble<gbrl::greedy<gbrl::l2>> forest_model(fit_with(1));
    for (int t = 0; t < 1000; ++t) forest_model.step(x.topRows(256), g.topRows(256));
    const auto ppo_with = [&](int threads) {
        using env = gbrl::time_limit<gbrl::cartpole>;
        using ac = gbrl::rl::shared_actor_critic<gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>>;
        gbrl::rl::on_policy_config c;
        c.total_steps = 65536;
        c.n_threads = threads;
        const auto settings = gbrl::rl::actor_critic_settings_of(c, 4, 2);
        gbrl::rl::on_policy_trainer<ac, gbrl::rl::categorical, gbrl::rl::ppo, env> trainer(
            c, ac(settings), gbrl::rl::categorical(2), gbrl::rl::ppo_of(c), env{});
        trainer.train();
    };

    std::vector<case_result> results;
    // The cores this process may run on (taskset narrows them): one busy process for each.
    cpu_set_t mask;
    CPU_ZERO(&mask);
    const unsigned cores = ::sched_getaffinity(0, sizeof mask, &mask) == 0
                               ? static_cast<unsigned>(CPU_COUNT(&mask))
                               : std::max(1u, std::thread::hardware_concurrency());
    for (const bool loaded : {false, true}) {
        std::unique_ptr<load_generator> load;
        if (loaded) load = std::make_unique<load_generator>(cores);
        const std::string setting = loaded ? "loaded" : "idle";
        case_result fit{"fit N 2048, F 64, depth 4, 1 output", setting};
        case_result predict{"predict 2048 rows, 1000 depth-4 trees", setting};
        case_result ppo{"PPO CartPole 65536 steps", setting};
        for (const int threads : {1, 2}) {
            gbrl::ensemble<gbrl::greedy<gbrl::l2>> model(fit_with(threads));
            const double fit_s = median_of([&] { model.step(x, g); }, repetitions);
            const auto reader = gbrl::from_json_document<gbrl::ensemble<gbrl::greedy<gbrl::l2>>>([&] {
                nlohmann::json document = gbrl::to_json_document(forest_model);
                document["model"]["settings"]["n_threads"] = threads;
                document["checksum"] = gbrl::detail::checksum_of(document["model"]);
                return document;
            }());
            const double predict_s = median_of(
                [&] {
                    const gbrl::row_matrix p = reader.predict(x);
                    (void)p;
                },
                repetitions);
            const double ppo_s = median_of([&] { ppo_with(threads); }, std::max(3, repetitions / 2));
            (threads == 1 ? fit.one_thread : fit.two_threads) = fit_s;
            (threads == 1 ? predict.one_thread : predict.two_threads) = predict_s;
            (threads == 1 ? ppo.one_thread : ppo.two_threads) = ppo_s;
        }
        results.push_back(fit);
        results.push_back(predict);
        results.push_back(ppo);
    }
    nlohmann::json report = nlohmann::json::array();
    std::printf("%-40s %-7s %12s %12s %8s\n", "case", "machine", "1 thread", "2 threads", "2t / 1t");
    for (const case_result& r : results) {
        std::printf("%-40s %-7s %10.3f ms %10.3f ms %8.2f\n", r.name.c_str(), r.setting.c_str(), 1e3 * r.one_thread,
                    1e3 * r.two_threads, r.two_threads / r.one_thread);
        report.push_back({{"case", r.name},
                          {"machine", r.setting},
                          {"one_thread_s", r.one_thread},
                          {"two_threads_s", r.two_threads},
                          {"ratio", r.two_threads / r.one_thread}});
    }
    std::ofstream(out) << report.dump(2) << '\n';
    return 0;
}
