#include <ringjump/optim/parallel/batch.hpp>

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <stdexcept>

#ifdef RINGJUMP_HAVE_MPI
#include <mpi.h>
#endif

#include <ringjump/sim/model/errors.hpp>

namespace ringjump::batch {

namespace {

int the_rank = 0, the_ranks = 1;
int own_stderr = 2;   // this rank's stderr before the silencing, for abort_all
Traffic the_traffic;

// Every item of `items` computed here, in parallel; an item's exception kept in errors[item].
void compute_all(const std::vector<int>& items, const std::function<void(int)>& compute,
                 std::vector<std::exception_ptr>& errors) {
    const int n = static_cast<int>(items.size());
    // No exception may leave the parallel loop (it would end the program): kept, raised after.
    // One item alone keeps every thread for its own loops (a robust shape's draws): one rank
    // per point of a CMA-ES generation, threads for the draws.
#pragma omp parallel for schedule(dynamic) if (n > 1)
    for (int m = 0; m < n; ++m) {
        const int i = items[static_cast<std::size_t>(m)];
        try {
            compute(i);
        } catch (...) {
            errors[static_cast<std::size_t>(i)] = std::current_exception();
        }
    }
}

#ifdef RINGJUMP_HAVE_MPI
bool joined = false;  // this Session called MPI_Init_thread

// A failed item, as every rank rethrows it.
enum class Kind : std::uint8_t { input = 1, unstable = 2, output = 3, other = 4 };

Kind kind_of(const std::exception_ptr& e, std::string& what) {
    try {
        std::rethrow_exception(e);
    } catch (const InputError& x) {
        what = x.what();
        return Kind::input;
    } catch (const UnstableError& x) {
        what = x.what();
        return Kind::unstable;
    } catch (const IoError& x) {
        what = x.what();
        return Kind::output;
    } catch (const std::filesystem::filesystem_error& x) {
        what = x.what();
        return Kind::output;
    } catch (const std::exception& x) {
        what = x.what();
        return Kind::other;
    } catch (...) {
        what = "an exception of unknown type";
        return Kind::other;
    }
}

[[noreturn]] void throw_as(Kind kind, const std::string& what) {
    switch (kind) {
        case Kind::input: throw InputError(what);
        case Kind::unstable: throw UnstableError(what);
        case Kind::output: throw IoError(what);
        default: throw std::runtime_error(what);
    }
}

// Started by a launcher: OpenMPI's mpirun, Slurm's srun (PMIx or PMI-2), MPICH's hydra. Alone,
// the program does not join MPI (a singleton MPI_Init is slow and may warn; nothing to share).
bool launched_by_mpi() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
        if (std::getenv(name)) return true;
    return false;
}

// Every rank's block of bytes to every rank, in rank order; offsets[r] is where rank r's starts.
std::string gather_blocks(const std::string& mine, std::vector<int>& offsets) {
    if (mine.size() > static_cast<std::size_t>(INT_MAX))
        throw std::runtime_error("batch: a rank's results exceed 2 GB, more than one gather can carry");
    int size = static_cast<int>(mine.size());
    std::vector<int> sizes(static_cast<std::size_t>(the_ranks));
    MPI_Allgather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, MPI_COMM_WORLD);
    offsets.assign(static_cast<std::size_t>(the_ranks) + 1, 0);
    for (int r = 0; r < the_ranks; ++r) {
        if (static_cast<long long>(offsets[r]) + sizes[r] > INT_MAX)
            throw std::runtime_error("batch: the results of a batch exceed 2 GB, more than one gather can carry");
        offsets[r + 1] = offsets[r] + sizes[r];
    }
    std::string all(static_cast<std::size_t>(offsets.back()), '\0');
    MPI_Allgatherv(mine.data(), size, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE,
                   MPI_COMM_WORLD);
    the_traffic.bytes += static_cast<long long>(all.size()) +
                         static_cast<long long>(sizeof(int)) * the_ranks;
    return all;
}
#endif

}  // namespace

Session::Session([[maybe_unused]] int& argc, [[maybe_unused]] char**& argv) {
#ifdef RINGJUMP_HAVE_MPI
    if (!launched_by_mpi()) return;
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    joined = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &the_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &the_ranks);
    if (the_rank != 0) {
        std::fflush(stdout);
        std::fflush(stderr);
        own_stderr = dup(2);
        if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr))
            abort_all(1, "cannot silence this rank's output (/dev/null)");
    }
#endif
}

Session::~Session() {
#ifdef RINGJUMP_HAVE_MPI
    if (!joined) return;
    if (the_rank == 0 && std::getenv("RINGJUMP_BATCH_STATS"))
        std::fprintf(stderr, "ringjump: %d ranks x %d threads; %ld batches gathered, %ld items, "
                     "%lld bytes received per rank (%.0f per batch)\n",
                     the_ranks, omp_get_max_threads(), the_traffic.batches, the_traffic.items,
                     the_traffic.bytes,
                     the_traffic.batches ? static_cast<double>(the_traffic.bytes) / the_traffic.batches : 0.0);
    MPI_Finalize();
#endif
}

int rank() { return the_rank; }
int ranks() { return the_ranks; }

int share(int count) {
    return count > the_rank ? (count - the_rank + the_ranks - 1) / the_ranks : 0;
}

int largest(int value) {
#ifdef RINGJUMP_HAVE_MPI
    if (the_ranks > 1) {
        int out = value;
        MPI_Allreduce(&value, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
        return out;
    }
#endif
    return value;
}

void abort_all(int exit_code, const std::string& what) {
    const std::string line = "ringjump: error" +
                             (the_rank == 0 ? std::string() : " (rank " + std::to_string(the_rank) + ")") +
                             ": " + what + "\n";
    if (write(own_stderr, line.data(), line.size()) < 0) {
        // Nothing more can be said: the exit code still tells.
    }
#ifdef RINGJUMP_HAVE_MPI
    if (joined) MPI_Abort(MPI_COMM_WORLD, exit_code);
#endif
    std::_Exit(exit_code);
}

Traffic traffic() { return the_traffic; }

const char* Reader::take(std::size_t n) {
    if (n > size_ - offset_) throw std::logic_error("batch: an item's bytes end early (mismatched encoding)");
    const char* p = data_ + offset_;
    offset_ += n;
    return p;
}

namespace detail {

void run_items(int count, const std::function<void(int)>& compute,
               const std::function<void(int, Writer&)>& encode,
               const std::function<void(int, Reader&)>& decode) {
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(std::max(count, 0)));
    std::vector<int> mine;
    for (int i = the_rank; i < count; i += the_ranks) mine.push_back(i);
    if (the_ranks == 1) {  // the plain OpenMP loop: errors as they were thrown, the first first
        compute_all(mine, compute, errors);
        for (const std::exception_ptr& e : errors)
            if (e) std::rethrow_exception(e);
        return;
    }
#ifdef RINGJUMP_HAVE_MPI
    // Funneled MPI: a gather from a worker thread, or from inside a parallel region, would
    // break it (or pair with another thread's gather): a bug, said so.
    int is_main = 0;
    MPI_Is_thread_main(&is_main);
    if (!is_main || omp_in_parallel())
        throw std::logic_error("batch::run with several MPI ranks must be called from the main thread, "
                               "outside any parallel region");
    compute_all(mine, compute, errors);
    // This rank's block: for each of its items, the index, 0 and the result's bytes, or 1, the
    // error's kind and its message.
    Writer block;
    for (const int i : mine) {
        block.raw(static_cast<std::int32_t>(i));
        if (const std::exception_ptr& e = errors[static_cast<std::size_t>(i)]) {
            std::string what;
            const Kind kind = kind_of(e, what);
            block.raw(std::uint8_t{1});
            block.raw(kind);
            block.text(what);
        } else {
            Writer result;
            encode(i, result);
            block.raw(std::uint8_t{0});
            block.text(result.bytes());
        }
    }
    std::vector<int> offsets;
    const std::string all = gather_blocks(block.bytes(), offsets);
    ++the_traffic.batches;
    the_traffic.items += count;
    // Every rank reads every block, its own included, so that all see the same first failure.
    int failed_item = -1, failed_rank = -1;
    Kind failed_kind = Kind::other;
    std::string failed_what;
    for (int r = 0; r < the_ranks; ++r) {
        Reader in(all.data() + offsets[r], static_cast<std::size_t>(offsets[r + 1] - offsets[r]));
        while (!in.at_end()) {
            const int i = in.raw<std::int32_t>();
            if (in.raw<std::uint8_t>() != 0) {
                const Kind kind = in.raw<Kind>();
                std::string what = in.text();
                if (failed_item < 0 || i < failed_item) {
                    failed_item = i;
                    failed_rank = r;
                    failed_kind = kind;
                    failed_what = std::move(what);
                }
                continue;
            }
            const std::string bytes = in.text();
            if (r == the_rank) continue;  // computed here: already in place
            Reader result(bytes.data(), bytes.size());
            decode(i, result);
            if (!result.at_end()) throw std::logic_error("batch: an item's bytes are longer than its result");
        }
    }
    if (failed_item >= 0)
        throw_as(failed_kind, "rank " + std::to_string(failed_rank) + ", item " +
                                  std::to_string(failed_item) + ": " + failed_what);
#else
    (void)encode;
    (void)decode;
#endif
}

}  // namespace detail

}  // namespace ringjump::batch
