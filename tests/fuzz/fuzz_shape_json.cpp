// Fuzz target: shape problem files (sim/io/problem.cpp load_shape_problem), then the shape they
// describe built at level 3 on its ring (make_scene) when its particle count is a buildable one.
#include <ringjump/sim/io/problem.hpp>
#include <ringjump/sim/io/ring.hpp>
#include <ringjump/sim/io/scene.hpp>

#include "fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return ringjump::fuzz::check_reader(data, size, [](const std::uint8_t* d, std::size_t n) {
        const std::string path = ringjump::fuzz::input_file(d, n, "shape.json");
        const ringjump::ShapeProblem problem = ringjump::load_shape_problem(path);
        if (problem.particles > ringjump::fuzz::kMaxParticlesBuilt) return;
        ringjump::SceneRequest request;
        request.shape = path;
        // On the file's own ring (a non-uniform one too), as simulate builds it.
        (void)ringjump::make_scene(request, ringjump::apply_ring(problem.ring, {}, path));
    });
}
