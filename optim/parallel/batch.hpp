// A batch of independent simulations spread over MPI ranks and OpenMP threads; every rank ends
// with every item's result, so it goes on with the same numbers on 1 process as on N.
#pragma once

#include <cstdint>
#include <cstring>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace ringjump::batch {

// MPI for the life of main: joined when the program was started by a launcher (mpirun, srun),
// with MPI_THREAD_FUNNELED (only the main thread calls MPI); a no-op otherwise and in a build
// without MPI. The other ranks' stdout and stderr go to /dev/null: rank 0 speaks for the run.
// Without a Session (the library, the tests, Python) there is one rank.
class Session {
public:
    Session(int& argc, char**& argv);
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;
};

int rank();   // this process's rank; 0 without MPI
int ranks();  // processes in the run; 1 without MPI
inline bool is_root() { return rank() == 0; }  // rank 0 writes every output

// The items of a batch of `count` this rank runs: i with i % ranks() == rank().
int share(int count);

// The largest of every rank's `value`: a decision the ranks take together (to stop, say).
int largest(int value);

// Ends every rank at once with `exit_code`, after printing "ringjump: error: what" on this
// rank's own stderr ("error (rank R)" on another than rank 0): for an error only this rank met, which the others would wait on.
[[noreturn]] void abort_all(int exit_code, const std::string& what);

// What the gathers moved so far, as this rank received it (for the README's scaling notes;
// printed by rank 0 at the end when RINGJUMP_BATCH_STATS is set).
struct Traffic {
    long batches = 0;       // batches gathered between ranks (none with one rank)
    long items = 0;         // their items
    long long bytes = 0;    // bytes received, the counts' exchange included
};
Traffic traffic();

// An item's result as bytes, to be sent between ranks: numbers exactly as they are in memory,
// so a result read back is bitwise the one computed.
class Writer {
public:
    template <class T>
    void raw(const T& value) {
        static_assert(std::is_trivially_copyable_v<T>);
        const auto* p = reinterpret_cast<const char*>(&value);
        bytes_.append(p, sizeof value);
    }
    void text(const std::string& s) {
        raw(static_cast<std::uint64_t>(s.size()));
        bytes_.append(s);
    }
    const std::string& bytes() const { return bytes_; }

private:
    std::string bytes_;
};

class Reader {
public:
    Reader(const char* data, std::size_t size) : data_(data), size_(size) {}
    template <class T>
    T raw() {
        static_assert(std::is_trivially_copyable_v<T>);
        T value;
        std::memcpy(&value, take(sizeof value), sizeof value);
        return value;
    }
    std::string text() {
        const auto n = static_cast<std::size_t>(raw<std::uint64_t>());
        return std::string(take(n), n);
    }
    bool at_end() const { return offset_ == size_; }

private:
    const char* take(std::size_t n);  // std::logic_error past the end: a mismatched encoding
    const char* data_;
    std::size_t size_, offset_ = 0;
};

// The encodings of the common results; a type of its own gets put/get beside it (found by ADL).
inline void put(Writer& w, double x) { w.raw(x); }
inline void get(Reader& r, double& x) { x = r.raw<double>(); }
inline void put(Writer& w, const std::string& s) { w.text(s); }
inline void get(Reader& r, std::string& s) { s = r.text(); }
inline void put(Writer& w, const std::optional<double>& x) {
    w.raw(static_cast<std::uint8_t>(x.has_value()));
    w.raw(x.value_or(0.0));
}
inline void get(Reader& r, std::optional<double>& x) {
    const bool has = r.raw<std::uint8_t>() != 0;
    const double value = r.raw<double>();
    x = has ? std::optional<double>(value) : std::nullopt;
}

namespace detail {
// The engine of run(): computes this rank's items (OpenMP threads inside), then with several
// ranks encodes them, gathers every rank's to every rank and decodes the others'.
void run_items(int count, const std::function<void(int)>& compute,
               const std::function<void(int, Writer&)>& encode,
               const std::function<void(int, Reader&)>& decode);
}  // namespace detail

// item(i) for i = 0..count-1, each on one rank (i % ranks()), in parallel threads inside it (a
// rank's only item keeps the threads for its own parallel loops);
// the results in item order, the same on every rank. An item's exception is kept and, once
// every rank has its results, thrown on every rank: on one rank as it was; with several, as the
// same type (InputError, UnstableError, IoError, else std::runtime_error) saying
// "rank R, item I: what", the lowest failing item's. Called from the main thread only.
template <class T, class Item>
std::vector<T> run(int count, Item&& item) {
    std::vector<T> results(static_cast<std::size_t>(count));
    detail::run_items(
        count, [&](int i) { results[static_cast<std::size_t>(i)] = item(i); },
        [&](int i, Writer& w) { put(w, results[static_cast<std::size_t>(i)]); },
        [&](int i, Reader& r) { get(r, results[static_cast<std::size_t>(i)]); });
    return results;
}

}  // namespace ringjump::batch
