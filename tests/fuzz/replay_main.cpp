// The replay driver of a fuzz target in the ordinary build (no libFuzzer): runs the target on
// every file of its seed corpus, then on inputs made from them by deterministic mutations (the
// kinds of damage a file meets: flipped and cut bytes, insertions, duplicated keys and lines,
// huge and non-finite numbers, a BOM, CRLF, two files spliced). A finding aborts inside the
// target; the input is then saved to replay-finding-<target>.bin in the current folder.
//
//   fuzz_replay_<target> CORPUS_DIR [--generated N] [--seed S] [--save-generated DIR]
#include <algorithm>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

// The input being run, for the crash handler (which may only use async-signal-safe calls).
const std::string* current_input = nullptr;
char current_name[256] = "";
char finding_path[512] = "";

void on_crash(int signal) {
    const char* what = signal == SIGABRT ? "abort" : signal == SIGSEGV ? "segmentation fault"
                     : signal == SIGFPE  ? "floating-point exception" : "bus error";
    auto say = [](const char* s) { (void)!::write(2, s, std::strlen(s)); };
    say("replay: finding (");
    say(what);
    say(") on input ");
    say(current_name);
    if (current_input) {
        const int fd = ::open(finding_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            (void)!::write(fd, current_input->data(), current_input->size());
            ::close(fd);
            say("; saved to ");
            say(finding_path);
        }
    }
    say("\n");
    std::signal(signal, SIG_DFL);
    std::raise(signal);
}

std::string read_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Tokens a reader must survive in place of a number or between fields.
const std::vector<std::string> kNumbers = {
    "1e400", "-1e400", "1e-400", "99999999999999999999", "-99999999999999999999", "1e9", "1e10",
    "1e300", "-1e300", "-1", "0", "-0", "1e-300", "nan", "NaN", "inf", "-inf", "Infinity", "0x10",
    "1.5", "2147483648", "-2147483649", "9223372036854775808", "4294967296", "1e", ".", "-", "+1", "007"};
const std::vector<std::string> kTokens = {
    "\xEF\xBB\xBF", "\r\n", "\n", ",", ",,", "\"", "\"\"", ":", "null", "[]", "{}", "true", "[",
    "{", "]", "}", "\\", "\\u0000", "#", " ", "\t", "\xff", "\x80", std::string(1, '\0'),
    "\"x\": 1,", "\"particles\": 1e9,", "\"level\": 9,"};

class Mutator {
public:
    explicit Mutator(std::uint64_t seed) : random_(seed) {}

    // mt19937_64's sequence is fixed by the standard; the distributions are not, so the
    // numbers are drawn by hand and the inputs are the same on every platform.
    std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(random_() % n); }

    std::string mutate(std::string s, const std::vector<std::string>& corpus) {
        const std::size_t count = 1 + below(3);
        for (std::size_t i = 0; i < count; ++i) s = mutate_once(std::move(s), corpus);
        return s;
    }

private:
    std::mt19937_64 random_;

    const std::string& pick(const std::vector<std::string>& v) { return v[below(v.size())]; }

    std::vector<std::size_t> line_starts(const std::string& s) {
        std::vector<std::size_t> starts = {0};
        for (std::size_t i = 0; i + 1 < s.size(); ++i)
            if (s[i] == '\n') starts.push_back(i + 1);
        return starts;
    }

    std::string mutate_once(std::string s, const std::vector<std::string>& corpus) {
        switch (below(12)) {
            case 0:  // flip a bit
                if (!s.empty()) s[below(s.size())] ^= static_cast<char>(1u << below(8));
                break;
            case 1:  // cut the file short
                s.resize(below(s.size() + 1));
                break;
            case 2: {  // delete a run of bytes
                const std::size_t at = below(s.size() + 1);
                s.erase(at, 1 + below(16));
                break;
            }
            case 3:  // insert a token
                s.insert(below(s.size() + 1), pick(kTokens));
                break;
            case 4: {  // insert random bytes
                std::string bytes(1 + below(8), '\0');
                for (char& c : bytes) c = static_cast<char>(below(256));
                s.insert(below(s.size() + 1), bytes);
                break;
            }
            case 5:
            case 6: {  // replace a number by a huge, tiny, non-finite or malformed one
                std::vector<std::size_t> starts;
                for (std::size_t i = 0; i < s.size(); ++i)
                    if (std::isdigit(static_cast<unsigned char>(s[i])) &&
                        (i == 0 || !std::isdigit(static_cast<unsigned char>(s[i - 1]))))
                        starts.push_back(i);
                if (starts.empty()) break;
                std::size_t a = starts[below(starts.size())];
                if (a > 0 && s[a - 1] == '-') --a;
                std::size_t b = a;
                while (b < s.size() && std::strchr("0123456789.eE+-", s[b])) ++b;
                s.replace(a, b - a, pick(kNumbers));
                break;
            }
            case 7: {  // duplicate a JSON key with its value: "k": v, "k": v
                std::vector<std::size_t> keys;
                for (std::size_t i = 0; i + 1 < s.size(); ++i)
                    if (s[i] == '"' && s[i + 1] == ':') keys.push_back(i);
                for (std::size_t i = 0; i + 2 < s.size(); ++i)
                    if (s[i] == '"' && s[i + 1] == ' ' && s[i + 2] == ':') keys.push_back(i);
                if (keys.empty()) break;
                const std::size_t close = keys[below(keys.size())];
                const std::size_t open = s.rfind('"', close == 0 ? 0 : close - 1);
                if (open == std::string::npos) break;
                std::size_t end = s.find_first_of(",}\n", close);
                if (end == std::string::npos) end = s.size();
                s.insert(open, s.substr(open, end - open) + ",");
                break;
            }
            case 8: {  // duplicate, drop or swap lines (rows of a CSV or a checkpoint)
                const std::vector<std::size_t> starts = line_starts(s);
                const std::size_t k = below(starts.size());
                const std::size_t begin = starts[k];
                const std::size_t end = k + 1 < starts.size() ? starts[k + 1] : s.size();
                std::string line = s.substr(begin, end - begin);
                const std::size_t how = below(3);
                if (how == 0) s.insert(begin, line);
                else if (how == 1) s.erase(begin, end - begin);
                else if (starts.size() > 1) {
                    s.erase(begin, end - begin);
                    const std::vector<std::size_t> rest = line_starts(s);
                    s.insert(rest[below(rest.size())], line);
                }
                break;
            }
            case 9:  // line ends as Windows writes them, or a byte order mark
                if (below(2) == 0) {
                    std::string out;
                    for (char c : s) {
                        if (c == '\n') out += '\r';
                        out += c;
                    }
                    s = out;
                } else {
                    s.insert(0, "\xEF\xBB\xBF");
                }
                break;
            case 10: {  // splice with another file of the corpus
                const std::string& other = pick(corpus);
                const std::size_t cut = below(s.size() + 1);
                const std::size_t from = below(other.size() + 1);
                s = s.substr(0, cut) + other.substr(from);
                break;
            }
            case 11: {  // repeat a run of bytes many times (long lines, deep nesting, many rows)
                if (s.empty()) break;
                const std::size_t at = below(s.size());
                const std::string run = s.substr(at, 1 + below(32));
                std::string repeated;
                for (std::size_t i = 0, n = 2 + below(200); i < n; ++i) repeated += run;
                s.insert(at, repeated);
                break;
            }
        }
        return s;
    }
};

int usage() {
    std::fprintf(stderr,
                 "usage: fuzz_replay_TARGET CORPUS_DIR [--generated N] [--seed S] "
                 "[--save-generated DIR]\n");
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) return usage();
    const std::filesystem::path corpus_dir = argv[1];
    long generated = 2000;
    std::uint64_t seed = 1;
    std::string save_dir;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--generated" && i + 1 < argc) generated = std::stol(argv[++i]);
        else if (a == "--seed" && i + 1 < argc) seed = std::stoull(argv[++i]);
        else if (a == "--save-generated" && i + 1 < argc) save_dir = argv[++i];
        else return usage();
    }
    const std::string target = std::filesystem::path(argv[0]).filename().string();
    std::snprintf(finding_path, sizeof finding_path, "replay-finding-%s.bin", target.c_str());
    for (int s : {SIGABRT, SIGSEGV, SIGFPE, SIGBUS}) std::signal(s, on_crash);

    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(corpus_dir))
        if (entry.is_regular_file()) files.push_back(entry.path());
    std::sort(files.begin(), files.end());  // the same inputs in the same order everywhere
    if (files.empty()) {
        std::fprintf(stderr, "replay: no files in %s\n", corpus_dir.c_str());
        return 2;
    }
    std::vector<std::string> corpus;
    for (const auto& f : files) corpus.push_back(read_file(f));

    const auto t0 = std::chrono::steady_clock::now();
    double slowest_s = 0;
    std::string slowest;
    auto run = [&](const std::string& input, const std::string& name) {
        current_input = &input;
        std::snprintf(current_name, sizeof current_name, "%s", name.c_str());
        const auto start = std::chrono::steady_clock::now();
        LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (s > slowest_s) slowest_s = s, slowest = name;
    };
    for (std::size_t k = 0; k < files.size(); ++k) run(corpus[k], files[k].filename().string());
    Mutator mutator(seed);
    for (long n = 0; n < generated; ++n) {
        const std::size_t k = mutator.below(corpus.size());
        const std::string input = mutator.mutate(corpus[k], corpus);
        const std::string name = "generated " + std::to_string(n) + " (from " +
                                 files[k].filename().string() + ", seed " + std::to_string(seed) + ")";
        if (!save_dir.empty()) {
            std::ofstream(std::filesystem::path(save_dir) / ("generated-" + std::to_string(n)),
                          std::ios::binary)
                << input;
        }
        run(input, name);
    }
    const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("replay %s: %zu corpus files and %ld generated inputs in %.1f s, no finding "
                "(slowest %.3f s: %s)\n",
                target.c_str(), files.size(), generated, total_s, slowest_s, slowest.c_str());
    return 0;
}
