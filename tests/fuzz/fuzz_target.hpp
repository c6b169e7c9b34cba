// What every fuzz target shares: the size bound, the input as a file for the path-taking
// readers, and the rule that a reader either succeeds or throws ringjump::InputError.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <typeinfo>
#include <unistd.h>

#include <ringjump/sim/model/errors.hpp>

namespace ringjump::fuzz {

// Larger inputs add run time without new paths through a reader (the files it reads are small).
constexpr std::size_t kMaxInputBytes = 64 * 1024;

// The size a target lets through to the expensive stage after the reader (building a shape,
// the self-distance check): bounded so that one input takes milliseconds, not seconds.
constexpr long kMaxParticlesBuilt = 2048;

// A file holding the input, in a folder of this process (the readers take paths).
inline std::string input_file(const std::uint8_t* data, std::size_t size, const std::string& name) {
    static const std::filesystem::path folder = [] {
        std::filesystem::path p = std::filesystem::temp_directory_path() /
                                  ("ringjump-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(p);
        std::atexit([] {
            std::error_code ignored;
            std::filesystem::remove_all(std::filesystem::temp_directory_path() /
                                            ("ringjump-fuzz-" + std::to_string(::getpid())),
                                        ignored);
        });
        return p;
    }();
    const std::filesystem::path path = folder / name;
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) {
        std::fprintf(stderr, "fuzz: cannot write the input file %s\n", path.c_str());
        std::abort();
    }
    return path.string();
}

// Runs `read` on the input. Success and InputError are the two answers a reader may give;
// anything else (another exception) is a finding: it is printed and the process aborts, so that
// libFuzzer keeps the input and the replay test fails.
template <class Read>
int check_reader(const std::uint8_t* data, std::size_t size, Read&& read) {
    if (size > kMaxInputBytes) return -1;  // not added to the corpus
    try {
        read(data, size);
    } catch (const InputError&) {
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz: finding: %s escaped the reader: %s\n", typeid(e).name(), e.what());
        std::abort();
    } catch (...) {
        std::fprintf(stderr, "fuzz: finding: a non-standard exception escaped the reader\n");
        std::abort();
    }
    return 0;
}

}  // namespace ringjump::fuzz
