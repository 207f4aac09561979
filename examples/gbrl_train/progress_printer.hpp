#pragma once
// What gbrl_train shows while it trains: a line per progress report, and on a terminal a live bar
// under them that is redrawn after every rollout.

#include <gbrl/rl/trainers/learning_curve.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <unistd.h> // for isatty

namespace gbrl_train {

class progress_printer {
  public:
    explicit progress_printer(long long total_steps, bool quiet)
        : total_steps_(total_steps), quiet_(quiet), live_(!quiet && isatty(fileno(stdout)) != 0) {}

    void line(const gbrl::rl::progress_record& r) {
        if (quiet_) return;
        clear_bar();
        std::printf("steps %9lld | %7.0f steps/s | return %8.2f | length %6.1f | episodes %6lld | trees %6lld | "
                    "pi %8.4f | v %8.4f | kl %.5f | clip %.3f\n",
                    r.steps, r.steps_per_second, r.mean_return, r.mean_length, r.episodes, r.trees, r.policy_loss,
                    r.value_loss, r.approx_kl, r.clip_fraction);
        last_return_ = r.mean_return;
        std::fflush(stdout);
    }

    void bar(long long steps, double seconds) {
        if (!live_) return;
        constexpr int k_width = 30;
        const double fraction = std::min(1.0, static_cast<double>(steps) / static_cast<double>(total_steps_));
        const int filled = static_cast<int>(fraction * k_width);
        const double eta = fraction > 0 ? seconds * (1 - fraction) / fraction : 0;
        std::printf("\r\033[K[%s%s] %5.1f%%  %lld/%lld steps  %.0fs elapsed  ~%.0fs left  return %.1f",
                    std::string(static_cast<std::size_t>(filled), '#').c_str(),
                    std::string(static_cast<std::size_t>(k_width - filled), '.').c_str(), 100 * fraction, steps,
                    total_steps_, seconds, eta, last_return_);
        std::fflush(stdout);
        bar_shown_ = true;
    }

    void clear_bar() {
        if (bar_shown_) std::printf("\r\033[K");
        bar_shown_ = false;
    }

  private:
    long long total_steps_;
    bool quiet_;
    bool live_;
    bool bar_shown_ = false;
    double last_return_ = std::nan("");
};

} // namespace gbrl_train
