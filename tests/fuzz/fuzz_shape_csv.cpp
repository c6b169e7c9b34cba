// Fuzz target: files of particle coordinates (sim/shapes/shapes.cpp read_shape_csv), then the check
// and projection of the traced shape (prepare_traced_shape) for a buildable particle count, and
// the same points as an outline resampled to 64 particles (outline.hpp, ring_from_outline).
#include <ringjump/sim/shapes/outline.hpp>
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/shapes/shapes.hpp>

#include "fuzz_target.hpp"
#include <ringjump/sim/io/shape_files.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        const std::string path = ringjump::fuzz::input_file(d, n, "shape.csv");
        const ringjump::Points raw = ringjump::read_shape_csv(path);
        if (raw.cols() > ringjump::fuzz::kMaxParticlesBuilt) return;
        try {  // the same points as an outline (--resample), to 64 particles
            const ringjump::Model ring = ringjump::make_model(ringjump::PhysicalConstants{}, 64);
            (void)ringjump::ring_from_outline(ring, ringjump::clean_outline(raw, 1.0, path), std::nullopt, path);
        } catch (const ringjump::InputError&) {
        }
        const ringjump::Model model =
            ringjump::make_model(ringjump::PhysicalConstants{}, static_cast<int>(raw.cols()));
        (void)ringjump::prepare_traced_shape(model, raw, path);
    });
}
