// Main of the GPU tests: where no CUDA device can be used (CI), says so and returns 77, which CTest
// reports as a skipped test (SKIP_RETURN_CODE), instead of running them.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <gbrl/backend/cuda.hpp>

#include <cstdio>

int main(int argc, char** argv) {
    if (!gbrl::cuda_detail::device_available()) {
        std::printf("gbrl cuda tests SKIPPED: %s\n", gbrl::cuda_detail::device_description().c_str());
        return 77;
    }
    std::printf("gbrl cuda tests on %s\n", gbrl::cuda_detail::device_description().c_str());
    return Catch::Session().run(argc, argv);
}
