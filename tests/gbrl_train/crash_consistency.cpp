// Crash consistency of gbrl_train's checkpoints: runs killed with SIGKILL at many moments, inside
// checkpoint writes (steered by the GBRL_TEST_KILL_AT hook of gbrl/rl/trainers/checkpoint.hpp) and at
// random times, are resumed until they finish (a run killed before it wrote its config.json had not
// begun, and is started again); every resumption must continue, and every finished run
// must end with the model and the summary of the uninterrupted run, bit for bit, and a progress log
// without repeated rows.
//
//   crash_consistency GBRL_TRAIN WORK_DIR
//
// Exit status 0 when every case passes, 1 otherwise (each failure is printed).

#include <gbrl/io/durable_file.hpp>
#include <gbrl/rl/trainers/checkpoint.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

namespace fs = std::filesystem;

constexpr const char* k_steps = "16384";
// Checkpoints every two rollouts (8 x 128 steps each): the start, 8 on the way, the end.
const std::vector<std::string> k_settings = {"--set", "checkpoint_interval=2048"};

struct outcome {
    bool killed = false; ///< ended by SIGKILL
    int status = -1;     ///< exit status otherwise
};

/// Runs gbrl_train with args, GBRL_TEST_KILL_AT=kill_at when not empty, and a SIGKILL after
/// kill_after_ms when positive.
outcome run(const std::string& program, const std::vector<std::string>& args, const std::string& kill_at,
            int kill_after_ms) {
    const pid_t child = ::fork();
    if (child == 0) {
        if (kill_at.empty())
            ::unsetenv("GBRL_TEST_KILL_AT");
        else
            ::setenv("GBRL_TEST_KILL_AT", kill_at.c_str(), 1);
        std::vector<char*> argv{const_cast<char*>(program.c_str())};
        for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        ::execv(program.c_str(), argv.data());
        std::_Exit(127);
    }
    if (kill_after_ms > 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(kill_after_ms));
        ::kill(child, SIGKILL);
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    if (WIFSIGNALED(status)) return {WTERMSIG(status) == SIGKILL, -1};
    return {false, WEXITSTATUS(status)};
}

std::vector<std::string> train_args(const fs::path& out) {
    std::vector<std::string> args{"--env",   "CartPole-v1",     "--algo", "ppo",   "--steps",   k_steps,
                                  "--quiet", "--eval-episodes", "2",      "--out", out.string()};
    args.insert(args.end(), k_settings.begin(), k_settings.end());
    return args;
}

std::vector<std::string> resume_args(const fs::path& out) {
    return {"--resume", "--out", out.string(), "--quiet", "--eval-episodes", "2"};
}

/// What must equal the uninterrupted run's: the model file's bytes and the deterministic part of the
/// summary (wall-clock times excluded).
struct result {
    std::vector<std::uint8_t> model;
    nlohmann::json summary;
    std::string problem; ///< empty when the progress log is sound
};

result result_of(const fs::path& out) {
    result r;
    r.model = gbrl::read_file_bytes(gbrl::rl::checkpoint_part_path(out / "checkpoint", "model.cbor"));
    std::ifstream in(out / "summary.json");
    const nlohmann::json summary = nlohmann::json::parse(in);
    for (const char* key : {"steps", "trees", "mean_return_last_100", "eval_mean_return", "eval_std_return"})
        r.summary[key] = summary.at(key);
    std::ifstream csv(out / "progress.csv");
    std::string line;
    std::getline(csv, line);
    long long last = -1;
    while (std::getline(csv, line)) {
        const long long steps = std::stoll(line.substr(0, line.find(',')));
        if (steps <= last) r.problem = "progress.csv repeats or reorders steps " + std::to_string(steps);
        last = steps;
    }
    return r;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: crash_consistency GBRL_TRAIN WORK_DIR\n");
        return 2;
    }
    const std::string program = argv[1];
    const fs::path work = argv[2];
    fs::remove_all(work);
    fs::create_directories(work);

    const fs::path reference_folder = work / "uninterrupted";
    const auto started = std::chrono::steady_clock::now();
    if (const outcome o = run(program, train_args(reference_folder), "", 0); o.killed || o.status != 0) {
        std::fprintf(stderr, "the uninterrupted run failed (status %d)\n", o.status);
        return 1;
    }
    const double reference_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
    const result reference = result_of(reference_folder);

    struct kill_case {
        std::string name;
        std::string kill_at;        ///< hook of the first run
        int kill_after_ms = 0;      ///< or a timed kill
        std::string resume_kill_at; ///< the first resumption killed too
    };
    std::vector<kill_case> cases;
    for (const char* save : {"1", "2", "5", "10"}) // the start, two on the way, the end
        for (const char* phase : {"begin", "part", "parts", "manifest", "committed", "cleaned"})
            cases.push_back({std::string("save ") + save + " at " + phase, std::string(save) + ":" + phase, 0, ""});
    std::mt19937 random(2026);
    std::uniform_real_distribution<double> moment(0.05, 0.95);
    for (int k = 0; k < 8; ++k) {
        const int ms = std::max(1, static_cast<int>(moment(random) * reference_ms));
        cases.push_back({"SIGKILL after " + std::to_string(ms) + " ms", "", ms, ""});
    }
    cases.push_back({"killed again while resuming", "3:parts", 0, "2:manifest"});
    cases.push_back({"killed again right after resuming", "6:committed", 0, "1:begin"});

    int failures = 0;
    int index = 0;
    for (const kill_case& c : cases) {
        const fs::path out = work / ("case-" + std::to_string(index++));
        const outcome first = run(program, train_args(out), c.kill_at, c.kill_after_ms);
        std::string problem;
        if (!first.killed && c.kill_after_ms == 0)
            problem = "the run was not killed (status " + std::to_string(first.status) + ")";
        int resumptions = 0;
        bool finished = !first.killed && first.status == 0;
        std::string kill_at = c.resume_kill_at;
        while (problem.empty() && !finished) {
            // Killed before it wrote config.json, the run had not begun: the same command starts it again.
            const bool begun = fs::exists(out / "config.json");
            const outcome again = run(program, begun ? resume_args(out) : train_args(out), kill_at, 0);
            ++resumptions;
            kill_at.clear();
            if (again.killed && resumptions == 1 && !c.resume_kill_at.empty()) continue;
            if (again.killed || again.status != 0)
                problem = "resumption " + std::to_string(resumptions) + " failed (status " +
                          std::to_string(again.status) + ")";
            finished = problem.empty();
            if (resumptions > 3) problem = "no end after 3 resumptions";
        }
        if (problem.empty()) {
            const result got = result_of(out);
            if (got.model != reference.model)
                problem = "the final model differs from the uninterrupted run's";
            else if (got.summary != reference.summary)
                problem = "the summary differs: " + got.summary.dump() + " against " + reference.summary.dump();
            else if (!got.problem.empty())
                problem = got.problem;
        }
        for (const auto& entry : fs::recursive_directory_iterator(out))
            if (problem.empty() && entry.path().extension() == ".tmp")
                problem = "a temporary file survived: " + entry.path().string();
        std::printf("%-36s %s%s\n", c.name.c_str(), problem.empty() ? "ok" : "FAILED: ", problem.c_str());
        if (!problem.empty())
            ++failures;
        else
            fs::remove_all(out);
    }
    std::printf("%zu kills, %d failed; uninterrupted run %.0f ms, %s trees\n", cases.size(), failures, reference_ms,
                reference.summary.at("trees").dump().c_str());
    return failures == 0 ? 0 : 1;
}
