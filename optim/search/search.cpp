#include <ringjump/optim/search/search.hpp>

#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlopt.hpp>
#include <random>
#include <sstream>
#include <utility>

#include <ringjump/optim/parallel/batch.hpp>
#include <ringjump/sim/model/errors.hpp>
#include <ringjump/sim/io/json_reader.hpp>
#include <ringjump/sim/model/limits.hpp>
#include <ringjump/sim/io/output.hpp>

#include <ringjump/optim/search/cmaes.hpp>

namespace ringjump::optim {

namespace {

using Clock = std::chrono::steady_clock;
using Json = nlohmann::json;

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool is_in(const std::vector<std::string>& names, const std::string& name) {
    for (const std::string& n : names)
        if (n == name) return true;
    return false;
}

nlopt::algorithm nlopt_algorithm(const std::string& name) {
    if (name == "crs2") return nlopt::GN_CRS2_LM;
    if (name == "direct-l") return nlopt::GN_DIRECT_L;
    if (name == "isres") return nlopt::GN_ISRES;
    if (name == "esch") return nlopt::GN_ESCH;
    if (name == "bobyqa") return nlopt::LN_BOBYQA;
    if (name == "cobyla") return nlopt::LN_COBYLA;
    if (name == "sbplx") return nlopt::LN_SBPLX;
    if (name == "neldermead") return nlopt::LN_NELDERMEAD;
    throw InputError("unknown algorithm '" + name + "'");
}

// A start's seed from the search's: distinct streams for distinct starts (splitmix64).
std::uint64_t start_seed(std::uint64_t seed, int start) {
    std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(start + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

Json record_json(const Record& r) {
    return {{"x", std::vector<double>(r.x.data(), r.x.data() + r.x.size())},
            {"score", r.score},
            {"constraints", r.constraints},
            {"valid", r.valid},
            {"unstable", r.unstable},
            {"explored", r.explored},
            {"wall_s", r.wall_s}};
}

// A record of a checkpoint, strictly: the keys record_json writes, x of the problem's
// dimension, every number finite. `reader` names the file and `path` the record.
Record record_from_json(const Json& j, const JsonReader& read, const std::string& path, int dimension) {
    read.only_keys(j, path, {"x", "score", "constraints", "valid", "unstable", "explored", "wall_s"});
    Record r;
    const std::vector<double> x = read.numbers(read.member(j, path, "x"), path + ".x");
    if (static_cast<int>(x.size()) != dimension)
        read.fail(path + ".x", std::to_string(x.size()) + " numbers, but the problem has " +
                                   std::to_string(dimension) + " variables");
    r.x = Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
    r.score = read.number(read.member(j, path, "score"), path + ".score");
    const std::vector<double> c = read.numbers(read.member(j, path, "constraints"), path + ".constraints");
    if (c.size() != r.constraints.size())
        read.fail(path + ".constraints", "expected " + std::to_string(r.constraints.size()) + " numbers");
    for (std::size_t i = 0; i < c.size(); ++i) r.constraints[i] = c[i];
    r.valid = read.flag(read.member(j, path, "valid"), path + ".valid");
    r.unstable = read.flag(read.member(j, path, "unstable"), path + ".unstable");
    if (j.contains("explored")) r.explored = read.flag(j.at("explored"), path + ".explored");
    r.wall_s = read.number(read.member(j, path, "wall_s"), path + ".wall_s");
    return r;
}

// The first key path at which two fingerprints differ ("constants.payloads"), for the message.
std::string first_difference(const Json& a, const Json& b, const std::string& path) {
    const std::string here = path.empty() ? "fingerprint" : path;
    if (a.is_object() && b.is_object()) {
        for (const auto& [key, value] : a.items()) {
            const std::string inner = path.empty() ? key : path + "." + key;
            if (!b.contains(key)) return inner;
            if (value != b.at(key)) return first_difference(value, b.at(key), inner);
        }
        for (const auto& [key, value] : b.items())
            if (!a.contains(key)) return path.empty() ? key : path + "." + key;
    }
    return here;
}

}  // namespace

// A record as bytes between MPI ranks (batch.hpp): a generation's evaluations are spread over them.
void put(batch::Writer& w, const Record& r) {
    w.raw(static_cast<std::int32_t>(r.x.size()));
    for (Eigen::Index i = 0; i < r.x.size(); ++i) w.raw(r.x(i));
    w.raw(r.score);
    for (const double c : r.constraints) w.raw(c);
    for (const bool flag : {r.valid, r.unstable, r.explored}) w.raw(static_cast<std::uint8_t>(flag));
    w.raw(r.wall_s);
}
void get(batch::Reader& in, Record& r) {
    r.x.resize(in.raw<std::int32_t>());
    for (Eigen::Index i = 0; i < r.x.size(); ++i) r.x(i) = in.raw<double>();
    r.score = in.raw<double>();
    for (double& c : r.constraints) c = in.raw<double>();
    for (bool* flag : {&r.valid, &r.unstable, &r.explored}) *flag = in.raw<std::uint8_t>() != 0;
    r.wall_s = in.raw<double>();
}

// FNV-1a over the records as written: a checkpoint edited by hand (or cut by a copy) is
// refused rather than replayed into another search.
std::string checkpoint_checksum(const Json& starts) {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char c : starts.dump()) {
        h ^= static_cast<unsigned char>(c);
        h *= 0x100000001b3ULL;
    }
    char text[20];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
    return text;
}

namespace {

// What every start shares: the clock, the progress bar, the checkpoint.
class Shared {
public:
    Shared(const SearchSettings& settings, int starts, std::vector<std::vector<Record>> replay)
        : settings_(settings), logs_(starts), replay_(std::move(replay)), started_(Clock::now()),
          tty_(isatty(fileno(stderr))) {}

    const SearchSettings& settings() const { return settings_; }

    // The reason to stop now, or empty. With several MPI ranks, the same on all: each rank's
    // clock and signals differ, and one that stopped alone would leave the others waiting.
    std::string stop_reason() const {
        std::string why = stop_requested() ? "interrupted"
                          : settings_.time_limit_s && seconds_since(started_) > *settings_.time_limit_s
                              ? "time limit"
                              : "";
        if (batch::ranks() == 1) return why;
        const int agreed = batch::largest(why == "interrupted" ? 2 : why.empty() ? 0 : 1);
        if (agreed == 2) stop_requested() = true;  // so every rank reports the interruption
        return agreed == 2 ? "interrupted" : agreed == 1 ? "time limit" : "";
    }

    void add(int start, const Record& record, bool fresh) {
        std::lock_guard lock(mutex_);
        logs_[start].push_back(record);
        ++done_;
        if (record.valid && (!best_ || record.score > *best_)) best_ = record.score;
        if (fresh) {
            ++fresh_;
            if (settings_.interrupt_after >= 0 && fresh_ >= settings_.interrupt_after)
                stop_requested() = true;
        }
        if (!settings_.checkpoint_path.empty() && seconds_since(last_write_) > 5 && replayed_locked())
            write_locked();
        show_progress_locked(false);
    }

    // The final write, after the starts have run (not after one failed: the file stays as it
    // was, whole).
    void write_checkpoint() {
        std::lock_guard lock(mutex_);
        if (!settings_.checkpoint_path.empty()) write_locked();
    }

    const std::vector<Record>& replay(int start) const { return replay_[start]; }

    void finish_progress() {
        std::lock_guard lock(mutex_);
        show_progress_locked(true);
        if (settings_.progress && tty_) std::fputc('\n', stderr);
    }

    long fresh() const { return fresh_; }

private:
    // Every start past the records its checkpoint held: until then the file is not touched, so
    // a checkpoint that fails to replay is left exactly as it was.
    bool replayed_locked() const {
        for (std::size_t k = 0; k < logs_.size(); ++k)
            if (logs_[k].size() < replay_[k].size()) return false;
        return true;
    }

    void write_locked() {
        if (!batch::is_root()) return;  // rank 0 writes every output
        Json starts = Json::array();
        for (std::size_t k = 0; k < logs_.size(); ++k) {
            // A start that stopped inside its replay (a target reached sooner) keeps every record
            // the checkpoint held: its log is a prefix of them.
            const std::vector<Record>& log = logs_[k].size() >= replay_[k].size() ? logs_[k] : replay_[k];
            Json records = Json::array();
            for (const Record& r : log) records.push_back(record_json(r));
            starts.push_back({{"records", records}});
        }
        const Json document = {{"format", "ringjump optimize checkpoint"},
                               {"version", 2},
                               {"fingerprint", settings_.fingerprint},
                               {"checksum", checkpoint_checksum(starts)},
                               {"starts", starts}};
        // Written beside and renamed over: a checkpoint is always whole.
        write_file_atomically(settings_.checkpoint_path, document.dump() + "\n");
        last_write_ = Clock::now();
    }

    void show_progress_locked(bool final) {
        if (!settings_.progress) return;
        const long total = settings_.evaluations * static_cast<long>(logs_.size());
        const double elapsed = seconds_since(started_);
        // A bar redrawn in place on a terminal; a line each tenth of the way in a log file.
        if (tty_) {
            if (!final && seconds_since(last_draw_) < 0.25) return;
        } else {
            const long tenth = std::max(total / 10, 1L);
            if (!final && done_ / tenth == drawn_tenths_) return;
            drawn_tenths_ = done_ / tenth;
        }
        last_draw_ = Clock::now();
        const double fraction = std::min(1.0, static_cast<double>(done_) / std::max(total, 1L));
        const int width = 24, filled = static_cast<int>(fraction * width);
        const double eta = fresh_ > 0 && fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
        char line[200];
        std::snprintf(line, sizeof line, "%soptimise [%.*s%*s] %6ld/%ld evaluations, best %.5g, "
                      "%.0f s, ETA %.0f s%s",
                      tty_ ? "\r" : "", filled, "########################", width - filled, "",
                      done_, total, best_.value_or(0.0), elapsed, final ? 0.0 : eta,
                      tty_ ? "   " : "\n");
        std::fputs(line, stderr);
        std::fflush(stderr);
    }

    const SearchSettings& settings_;
    std::mutex mutex_;
    std::vector<std::vector<Record>> logs_;
    const std::vector<std::vector<Record>> replay_;
    long done_ = 0, drawn_tenths_ = 0;
    std::atomic<long> fresh_ = 0;
    std::optional<double> best_;
    Clock::time_point started_, last_write_ = Clock::now(), last_draw_ = Clock::time_point{};
    bool tty_;
};

// One start: its stages, its evaluations (replayed from a checkpoint while it has them), its
// best point.
class StartRun {
public:
    StartRun(const ShapeObjective& objective, Shared& shared, int index)
        : objective_(objective), explore_(objective.exploring()), shared_(shared),
          replay_(shared.replay(index)) {
        result_.start = index;
        result_.seed = start_seed(shared.settings().seed, index);
    }

    StartResult run() {
        const SearchSettings& s = shared_.settings();
        const long local_budget =
            s.global == "none" ? s.evaluations
            : s.local == "none" ? 0
                                : std::lround(s.local_share * static_cast<double>(s.evaluations));
        Eigen::VectorXd x = first_point();
        if (s.global != "none") {
            // The global stage explores at the coarse step when there is one and a polish
            // follows at the fine step; alone, it searches at the fine step.
            exploring_ = objective_.explore_dt_s.has_value() && s.local != "none" && local_budget > 0;
            run_stage(s.global, x, s.evaluations - local_budget);
            exploring_ = false;
            if (result_.best_x.size() > 0) x = result_.best_x;
        }
        // The polish has what the global stage left, at least its share.
        if (s.local != "none" && local_budget > 0) run_stage(s.local, x, s.evaluations);
        if (result_.best_x.size() == 0) {  // stopped before the first evaluation
            result_.best_x = x;
            result_.best_score = -std::numeric_limits<double>::infinity();
        }
        result_.evaluations = static_cast<long>(result_.records.size());
        return std::move(result_);
    }

private:
    // Start 0 from the base shape; the others from a point drawn uniformly in the bounds.
    Eigen::VectorXd first_point() const {
        const Eigen::VectorXd lower = objective_.lower(), upper = objective_.upper();
        if (result_.start == 0) return objective_.start();
        std::mt19937_64 random(result_.seed);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        Eigen::VectorXd x(lower.size());
        for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = lower(i) + unit(random) * (upper(i) - lower(i));
        return x;
    }

    bool stopped() const { return !stop_reason_.empty(); }

    // The next evaluation: from the checkpoint while it lasts (the same point must come back,
    // or the search is not deterministic), else simulated.
    Record evaluate(const Eigen::VectorXd& x) {
        if (last_.x.size() == x.size() && last_.x == x) return last_;  // NLopt asks f, then c
        if (static_cast<long>(result_.records.size()) >= stage_limit_) {
            stop_reason_ = "evaluations";
            throw nlopt::forced_stop();
        }
        const std::size_t n = result_.records.size();
        Record r;
        bool fresh = false;
        if (n < replay_.size()) {
            r = replay_[n];
            if (r.x.size() != x.size() || r.x != x)
                throw InputError("checkpoint '" + shared_.settings().checkpoint_path +
                                 "': evaluation " + std::to_string(n + 1) + " of start " +
                                 std::to_string(result_.start) +
                                 " was at another point than the search asks for: it does not "
                                 "replay (left as it was; remove it or choose another --checkpoint)");
        } else {
            if (const std::string why = shared_.stop_reason(); !why.empty()) {
                stop_reason_ = why;
                throw nlopt::forced_stop();
            }
            r = simulate_record(x);
            fresh = true;
        }
        keep(r, fresh);
        return r;
    }

    // A generation at once: the points the checkpoint lacks are simulated in parallel.
    std::vector<Record> evaluate_batch(const std::vector<Eigen::VectorXd>& points) {
        const std::size_t first = result_.records.size();
        std::vector<Record> out(points.size());
        std::vector<int> missing;
        for (std::size_t k = 0; k < points.size(); ++k) {
            if (first + k < replay_.size()) {
                out[k] = replay_[first + k];
                if (out[k].x.size() != points[k].size() || out[k].x != points[k])
                    throw InputError("checkpoint '" + shared_.settings().checkpoint_path +
                                     "': evaluation " + std::to_string(first + k + 1) + " of start " +
                                     std::to_string(result_.start) +
                                     " (a CMA-ES generation) was at another point: it does not "
                                     "replay (left as it was; remove it or choose another --checkpoint)");
            } else {
                missing.push_back(static_cast<int>(k));
            }
        }
        if (!missing.empty()) {
            if (const std::string why = shared_.stop_reason(); !why.empty()) {
                // Keep the whole of what the checkpoint held, then stop.
                for (std::size_t k = 0; k < points.size() && first + k < replay_.size(); ++k)
                    keep(out[k], false);
                stop_reason_ = why;
                throw nlopt::forced_stop();
            }
            // Over the MPI ranks and their threads; each record depends on its point alone.
            const std::vector<Record> simulated = batch::run<Record>(
                static_cast<int>(missing.size()), [&](int m) { return simulate_record(points[missing[m]]); });
            for (std::size_t m = 0; m < missing.size(); ++m) out[missing[m]] = simulated[m];
        }
        for (std::size_t k = 0; k < points.size(); ++k) keep(out[k], first + k >= replay_.size());
        return out;
    }

    Record simulate_record(const Eigen::VectorXd& x) const {
        const auto t0 = Clock::now();
        const Evaluation e = optim::evaluate(exploring_ ? explore_ : objective_, x);
        return {x, e.score, e.constraints, e.valid, e.unstable, exploring_, seconds_since(t0)};
    }

    // The best point: among those at the fine step once there is one, the coarse step's error
    // being systematic (a coarse score is not compared with a fine one).
    void keep(const Record& r, bool fresh) {
        result_.records.push_back(r);
        last_ = r;
        const bool first_fine = !r.explored && !best_is_fine_;
        const bool same_step = r.explored != best_is_fine_;
        if (result_.best_x.size() == 0 || first_fine || (same_step && r.score > result_.best_score)) {
            result_.best_x = r.x;
            result_.best_score = r.score;
            result_.found_by = stage_;
            best_is_fine_ = !r.explored;
        }
        shared_.add(result_.start, r, fresh);
    }

    // Runs one stage from x0 until the start has made `limit` evaluations in all (or the stage
    // ends by itself, or the search is stopped).
    void run_stage(const std::string& algorithm, const Eigen::VectorXd& x0, long limit) {
        if (stopped()) return;
        stage_ = algorithm;
        stage_limit_ = limit;
        const Eigen::VectorXd lower = objective_.lower(), upper = objective_.upper();
        const long budget = limit - static_cast<long>(result_.records.size());
        if (budget <= 0) return;
        const SearchSettings& s = shared_.settings();
        if (algorithm == "cmaes") {
            CmaesSettings c;
            c.max_evaluations = budget;
            c.seed = result_.seed;
            if (s.target) c.stop_cost = -*s.target;
            try {
                const CmaesResult r = cmaes_minimize(
                    [&](const std::vector<Eigen::VectorXd>& points) {
                        std::vector<double> costs;
                        for (const Record& rec : evaluate_batch(points)) costs.push_back(-rec.score);
                        return costs;
                    },
                    lower, upper, x0, c);
                result_.stop_reason = r.stop_reason;
            } catch (const nlopt::forced_stop&) {
                result_.stop_reason = stop_reason_;
            }
            if (stop_reason_ == "evaluations") stop_reason_.clear();
            return;
        }
        const int n = objective_.dimension();
        nlopt::opt opt(nlopt_algorithm(algorithm), static_cast<unsigned>(n));
        opt.set_lower_bounds(std::vector<double>(lower.data(), lower.data() + n));
        opt.set_upper_bounds(std::vector<double>(upper.data(), upper.data() + n));
        opt.set_max_objective(
            [](unsigned dim, const double* x, double*, void* data) {
                auto* self = static_cast<StartRun*>(data);
                return self->keeping_errors(
                    [&] { return self->evaluate(Eigen::Map<const Eigen::VectorXd>(x, dim)).score; });
            },
            this);
        if (takes_constraints(algorithm))
            opt.add_inequality_mconstraint(
                [](unsigned m, double* c, unsigned dim, const double* x, double*, void* data) {
                    auto* self = static_cast<StartRun*>(data);
                    const Record r = self->keeping_errors(
                        [&] { return self->evaluate(Eigen::Map<const Eigen::VectorXd>(x, dim)); });
                    for (unsigned i = 0; i < m; ++i) c[i] = r.constraints[i];
                },
                this, std::vector<double>(kConstraintCount, 0.0));
        // One more than the budget: the stage is stopped at its limit by evaluate(), the same
        // way whether or not its evaluations are replayed.
        opt.set_maxeval(static_cast<int>(budget + 1));
        if (s.target) opt.set_stopval(*s.target);
        if (is_in(local_algorithms(), algorithm)) {
            opt.set_xtol_rel(1e-7);
            opt.set_ftol_rel(1e-9);
            // Polish near the start: a twentieth of each range.
            const Eigen::VectorXd step = 0.05 * (upper - lower);
            opt.set_initial_step(std::vector<double>(step.data(), step.data() + n));
        }
        nlopt::srand(result_.seed);  // NLopt's generator is per thread
        std::vector<double> x(x0.data(), x0.data() + n);
        double value = 0;
        try {
            const nlopt::result r = opt.optimize(x, value);
            result_.stop_reason = r == nlopt::STOPVAL_REACHED ? "target"
                                  : r == nlopt::MAXEVAL_REACHED ? "evaluations"
                                                                 : "converged";
        } catch (const nlopt::forced_stop&) {
            result_.stop_reason = stop_reason_;
        } catch (const nlopt::roundoff_limited&) {
            result_.stop_reason = "roundoff";
        }
        if (nlopt_error_) std::rethrow_exception(std::exchange(nlopt_error_, nullptr));
        if (stop_reason_ == "evaluations") stop_reason_.clear();  // the next stage may go on
    }

    // NLopt turns any other exception from the objective into a bare "nlopt failure": it is
    // kept here, NLopt is stopped, and it is thrown again once optimize() has returned.
    template <class F>
    auto keeping_errors(F&& f) -> decltype(f()) {
        try {
            return f();
        } catch (const nlopt::forced_stop&) {
            throw;
        } catch (const nlopt::roundoff_limited&) {
            throw;
        } catch (...) {
            nlopt_error_ = std::current_exception();
            throw nlopt::forced_stop();
        }
    }
    std::exception_ptr nlopt_error_;

    const ShapeObjective& objective_;
    const ShapeObjective explore_;  // at the exploration step (the objective itself without one)
    bool exploring_ = false;        // the stage running now evaluates at the exploration step
    bool best_is_fine_ = false;
    Shared& shared_;
    const std::vector<Record>& replay_;
    StartResult result_;
    Record last_;
    std::string stage_;
    long stage_limit_ = 0;
    std::string stop_reason_;
};

}  // namespace

std::vector<std::vector<Record>> read_checkpoint_file(const std::string& path,
                                                      const SearchSettings& settings, int dimension) {
    const JsonReader read{"checkpoint '" + path + "'"};
    const Json document = read_json_file(path);
    read.only_keys(document, "(top)", {"format", "version", "fingerprint", "checksum", "starts"});
    if (read.text(read.member(document, "(top)", "format"), "format") != "ringjump optimize checkpoint")
        read.fail("format", "not a ringjump optimize checkpoint");
    const long version = read.whole_in(read.member(document, "(top)", "version"), "version", 1, 2);
    if (const Json& saved = read.member(document, "(top)", "fingerprint"); saved != settings.fingerprint)
        throw InputError("checkpoint '" + path + "' belongs to another problem or other "
                         "settings (its " + first_difference(saved, settings.fingerprint, "") +
                         " differs from this run's); remove it or choose another --checkpoint");
    const Json& starts = read.array(read.member(document, "(top)", "starts"), "starts");
    if (version >= 2 &&
        read.text(read.member(document, "(top)", "checksum"), "checksum") != checkpoint_checksum(starts))
        read.fail("checksum", "does not match the records: the file was changed or cut "
                              "after it was written; remove it or choose another --checkpoint");
    if (starts.size() != static_cast<std::size_t>(settings.starts))
        read.fail("starts", std::to_string(starts.size()) + " starts, but the search has " +
                                std::to_string(settings.starts));
    std::vector<std::vector<Record>> logs(settings.starts);
    for (std::size_t k = 0; k < logs.size(); ++k) {
        const std::string path_k = "starts[" + std::to_string(k) + "]";
        read.only_keys(starts[k], path_k, {"records"});
        const Json& records = read.array(read.member(starts[k], path_k, "records"), path_k + ".records");
        // A start never evaluates more than its budget: more records are not of this search.
        if (static_cast<long>(records.size()) > settings.evaluations)
            read.fail(path_k + ".records", std::to_string(records.size()) +
                                               " records, more than the budget of " +
                                               std::to_string(settings.evaluations) + " evaluations per start");
        for (std::size_t i = 0; i < records.size(); ++i)
            logs[k].push_back(record_from_json(records[i], read,
                                               path_k + ".records[" + std::to_string(i) + "]", dimension));
    }
    return logs;
}

const std::vector<std::string>& global_algorithms() {
    static const std::vector<std::string> names = {"crs2", "direct-l", "isres", "esch", "cmaes"};
    return names;
}

const std::vector<std::string>& local_algorithms() {
    static const std::vector<std::string> names = {"bobyqa", "cobyla", "sbplx", "neldermead"};
    return names;
}

bool takes_constraints(const std::string& algorithm) {
    return algorithm == "isres" || algorithm == "cobyla";
}

std::atomic<bool>& stop_requested() {
    static std::atomic<bool> flag = false;
    return flag;
}

void validate(const SearchSettings& s) {
    auto list = [](const std::vector<std::string>& names) {
        std::string out;
        for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
        return out;
    };
    if (s.global != "none" && !is_in(global_algorithms(), s.global))
        throw InputError("unknown global algorithm '" + s.global + "' (" + list(global_algorithms()) +
                         " or none)");
    if (s.local != "none" && !is_in(local_algorithms(), s.local))
        throw InputError("unknown local algorithm '" + s.local + "' (" + list(local_algorithms()) +
                         " or none)");
    if (s.global == "none" && s.local == "none") throw InputError("both stages are 'none'");
    if (s.evaluations < 10) throw InputError("evaluations must be at least 10");
    if (s.evaluations > kMaxEvaluations)
        throw InputError("evaluations " + std::to_string(s.evaluations) + " above the limit of " +
                         std::to_string(kMaxEvaluations) + " per start");
    if (s.starts > kMaxStarts)
        throw InputError("starts " + std::to_string(s.starts) + " above the limit of " +
                         std::to_string(kMaxStarts));
    if (!(s.local_share > 0 && s.local_share < 1)) throw InputError("local_share must be in (0, 1)");
    if (s.starts < 1) throw InputError("starts must be at least 1");
    if (s.threads < 0) throw InputError("threads must be non-negative");
    if (s.time_limit_s && !(*s.time_limit_s > 0)) throw InputError("time limit must be positive");
    if (s.target && !std::isfinite(*s.target)) throw InputError("target must be finite");
}

SearchResult search(const ShapeObjective& objective, const SearchSettings& settings) {
    validate(objective);
    validate(settings);
    const auto t0 = Clock::now();
    std::vector<std::vector<Record>> replay(settings.starts);
    std::error_code missing;
    if (!settings.checkpoint_path.empty() && std::filesystem::exists(settings.checkpoint_path, missing))
        replay = read_checkpoint_file(settings.checkpoint_path, settings, objective.dimension());
    Shared shared(settings, settings.starts, std::move(replay));
    SearchResult result;
    result.starts.resize(settings.starts);
    std::vector<std::exception_ptr> errors(settings.starts);
    const int threads = settings.threads > 0 ? capped_threads(settings.threads) : omp_get_max_threads();
    // Starts in parallel; with one start, a CMA-ES generation is what runs in parallel. With
    // several MPI ranks the starts run one after another (every rank in step, MPI from the
    // main thread only) and each generation is spread over the ranks and their threads.
    const bool parallel_starts = settings.starts > 1 && batch::ranks() == 1;
#pragma omp parallel for schedule(dynamic) num_threads(threads) if (parallel_starts)
    for (int k = 0; k < settings.starts; ++k) {
        try {
            omp_set_num_threads(threads);
            result.starts[k] = StartRun(objective, shared, k).run();
        } catch (...) {
            errors[k] = std::current_exception();
            stop_requested() = true;
        }
    }
    bool failed = false;
    for (const std::exception_ptr& e : errors) failed = failed || e;
    if (!failed) shared.write_checkpoint();
    shared.finish_progress();
    result.interrupted = stop_requested().exchange(false);
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
    result.best_start = 0;
    for (const StartResult& s : result.starts) {
        if (s.best_score > result.starts[result.best_start].best_score) result.best_start = s.start;
        result.evaluations += s.evaluations;
        for (const Record& r : s.records) {
            result.invalid_evaluations += !r.valid && !r.unstable;
            result.unstable_evaluations += r.unstable;
        }
    }
    result.new_evaluations = shared.fresh();
    result.best_x = result.starts[result.best_start].best_x;
    result.best = evaluate(objective, result.best_x);
    result.wall_time_s = seconds_since(t0);
    return result;
}

Reached first_within(const StartResult& start, double value, double fraction) {
    Reached reached;
    double best = -std::numeric_limits<double>::infinity(), time = 0;
    for (std::size_t i = 0; i < start.records.size(); ++i) {
        time += start.records[i].wall_s;
        best = std::max(best, start.records[i].score);
        if (best >= value - fraction * std::abs(value)) {
            reached.evaluations = static_cast<long>(i + 1);
            reached.time_s = time;
            return reached;
        }
    }
    return reached;
}

}  // namespace ringjump::optim
