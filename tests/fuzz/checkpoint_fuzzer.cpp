// libFuzzer target for checkpoints: a small CartPole PPO trainer's checkpoint with one part
// replaced by the input, loaded with rl::load_checkpoint.
//
// Input: one mode byte, then the bytes of one file. The other files come from a real checkpoint
// saved once at start-up. Modes (the byte modulo 4):
//   0  the input is manifest.json;
//   1  the input is trainer.cbor, listed in a manifest that matches it (size and checksum), so
//      mutations get past the manifest to the trainer-state parser;
//   2  as 1, and the trainer part's own checksum is recomputed when the input parses, so mutations
//      also reach the state and config readers;
//   3  the input is trainer.cbor in the layout of before the manifest (no manifest.json).
// The input passes when the checkpoint loads or load_checkpoint throws a gbrl::error.

#include "checkpoint_setup.hpp"

namespace {

/// The manifest of the template with the trainer part's size and checksum set to those of bytes.
std::string manifest_listing(const gbrl_fuzz::template_checkpoint& t, const gbrl_fuzz::bytes_t& trainer) {
    nlohmann::json manifest = t.manifest;
    nlohmann::json& body = manifest["body"];
    for (nlohmann::json& part : body["parts"]) {
        if (part["name"] != "trainer.cbor") continue;
        part["bytes"] = trainer.size();
        part["fnv1a64"] = gbrl::detail::checksum_text(trainer);
    }
    manifest["checksum"] = gbrl::detail::checksum_of(body);
    return manifest.dump(2) + "\n";
}

/// The trainer part with its own checksum made to match its body, when it parses as such.
gbrl_fuzz::bytes_t resealed_trainer(std::span<const std::uint8_t> bytes) {
    try {
        nlohmann::json document = gbrl::detail::parse_bounded(bytes, gbrl::detail::encoding::cbor, "fuzz input");
        if (document.is_object() && document.contains("body"))
            document["checksum"] = gbrl::detail::checksum_of(document["body"]);
        return nlohmann::json::to_cbor(document);
    } catch (const gbrl::error&) {
        return {bytes.begin(), bytes.end()};
    }
}

void write_text(const std::filesystem::path& path, const std::string& text) {
    gbrl_fuzz::write_bytes(path, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    (void)
        gbrl_fuzz::saved_checkpoint(); // outside the timed inputs, and a failure here is a broken build, not a finding
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const gbrl_fuzz::template_checkpoint& t = gbrl_fuzz::saved_checkpoint();
    const gbrl_fuzz::split_input input = gbrl_fuzz::split(data, size);
    const std::uint8_t mode = input.mode;
    const std::span<const std::uint8_t> file = input.rest;
    const auto folder = gbrl_fuzz::scratch_folder("checkpoint") / "checkpoint";
    std::filesystem::remove_all(folder);
    const auto generation = folder / t.generation_folder;
    std::filesystem::create_directories(generation);
    const gbrl_fuzz::bytes_t bytes(file.begin(), file.end());
    switch (mode % 4) {
    case 0:
        gbrl_fuzz::write_bytes(generation / "model.cbor", t.model);
        gbrl_fuzz::write_bytes(generation / "trainer.cbor", t.trainer);
        gbrl_fuzz::write_bytes(folder / "manifest.json", bytes);
        break;
    case 1:
    case 2: {
        const gbrl_fuzz::bytes_t trainer = mode % 4 == 2 ? resealed_trainer(bytes) : bytes;
        gbrl_fuzz::write_bytes(generation / "model.cbor", t.model);
        gbrl_fuzz::write_bytes(generation / "trainer.cbor", trainer);
        write_text(folder / "manifest.json", manifest_listing(t, trainer));
        break;
    }
    default:
        gbrl_fuzz::write_bytes(folder / "model.cbor", t.model);
        gbrl_fuzz::write_bytes(folder / "trainer.cbor", bytes);
        break;
    }
    gbrl_fuzz::expect_library_outcome([&] {
        auto trainer =
            gbrl::rl::load_checkpoint<gbrl_fuzz::trainer_type>(folder, t.config, t.settings, gbrl::rl::categorical(2),
                                                               gbrl::rl::ppo_of(t.config), gbrl_fuzz::cartpole_env{});
        (void)trainer.steps();
    });
    return 0;
}
